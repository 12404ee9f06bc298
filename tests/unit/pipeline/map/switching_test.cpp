// SPDX-License-Identifier: MIT
// Key-image switching (Sec. II-D.2) on crafted sequences of match counts: one-frame blips
// do not switch, two consecutive frames do, either criterion suffices, the end of the map
// stops, and too few matches for long enough means lost.
#include "linenav/pipeline/map/switching.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

namespace linenav::map {
namespace {

// Between I_P and I_N, closer to I_P: nothing holds.
constexpr MatchCounts kNearP{.n_a_N_NN = 10, .n_P_a_N = 25, .n_a_NN = 20, .n_a_N = 40, .n_P_a = 50};
// Criterion 1 only: more three-view matches with (I_N, I_NN) than with (I_P, I_N), while
// the two-view counts still favour I_N over I_NN.
constexpr MatchCounts kC1{.n_a_N_NN = 30, .n_P_a_N = 20, .n_a_NN = 30, .n_a_N = 45, .n_P_a = 25};
// Criterion 2 only: no three-view matches at all (a sharp turn on bare walls), I_NN ahead of
// both I_N and I_P in two-view matches.
constexpr MatchCounts kC2{.n_a_N_NN = 0, .n_P_a_N = 0, .n_a_NN = 22, .n_a_N = 15, .n_P_a = 12};

std::vector<SwitchDecision> feed(KeySwitcher& s, const std::vector<MatchCounts>& frames) {
  std::vector<SwitchDecision> out;
  for (const MatchCounts& f : frames) out.push_back(s.update(f));
  return out;
}

using D = SwitchDecision;

TEST(Switching, CriteriaOnSingleFrames) {
  EXPECT_FALSE(criterion1(kNearP));
  EXPECT_FALSE(criterion2(kNearP));
  EXPECT_TRUE(criterion1(kC1));
  EXPECT_FALSE(criterion2(kC1));
  EXPECT_FALSE(criterion1(kC2));
  EXPECT_TRUE(criterion2(kC2));
  // Strict inequalities: ties do not count.
  EXPECT_FALSE(criterion1({.n_a_N_NN = 20, .n_P_a_N = 20}));
  // C2 needs I_NN ahead of both I_N and I_P.
  EXPECT_FALSE(criterion2({.n_a_NN = 22, .n_a_N = 15, .n_P_a = 22}));
  EXPECT_FALSE(criterion2({.n_a_NN = 22, .n_a_N = 22, .n_P_a = 12}));
}

TEST(Switching, OneFrameBlipsDoNotSwitch) {
  KeySwitcher s;
  const auto d = feed(s, {kNearP, kC1, kNearP, kC2, kNearP, kC1, kNearP, kNearP, kC2, kNearP});
  for (std::size_t i = 0; i < d.size(); ++i) EXPECT_EQ(d[i], D::stay) << "frame " << i;
}

TEST(Switching, TwoConsecutiveFramesSwitch) {
  KeySwitcher s;
  EXPECT_EQ(feed(s, {kNearP, kC1, kC1}), (std::vector<D>{D::stay, D::stay, D::switch_next}));
}

TEST(Switching, CriterionTwoAloneSwitches) {
  KeySwitcher s;
  EXPECT_EQ(feed(s, {kC2, kC2}), (std::vector<D>{D::stay, D::switch_next}));
}

// "At least one of the criteria for two consecutive images": each image may satisfy a
// different one.
TEST(Switching, EitherCriterionOnEachOfTheTwoFramesSwitches) {
  KeySwitcher s;
  EXPECT_EQ(feed(s, {kC1, kC2}), (std::vector<D>{D::stay, D::switch_next}));
  EXPECT_EQ(feed(s, {kC2, kC1}), (std::vector<D>{D::stay, D::switch_next}));
}

// After a switch the images compared are a new triple, so the count starts again: a run of
// five qualifying frames switches on the 2nd and the 4th.
TEST(Switching, TheCountRestartsAfterASwitch) {
  KeySwitcher s;
  EXPECT_EQ(feed(s, {kC1, kC1, kC1, kC1, kC1}),
            (std::vector<D>{D::stay, D::switch_next, D::stay, D::switch_next, D::stay}));
}

TEST(Switching, EndOfMapStops) {
  KeySwitcher s;
  MatchCounts last = kC1;  // even with counts that would switch
  last.has_NN = false;
  EXPECT_EQ(feed(s, {kNearP, kC1, last, last}), (std::vector<D>{D::stay, D::stay, D::end_of_map, D::end_of_map}));
}

// min_matches 8, lost after 10: a frame whose best two-view count is below 8 is poor.
TEST(Switching, TooFewMatchesForNFramesIsLostUntilReset) {
  SwitchingParams p;
  p.min_matches = 8;
  p.lost_after_frames = 10;
  KeySwitcher s(p);
  const MatchCounts poor{.n_a_N_NN = 0, .n_P_a_N = 0, .n_a_NN = 3, .n_a_N = 7, .n_P_a = 5};
  // Nine poor frames, a good one, then nine more: never ten in a row.
  for (int k = 0; k < 9; ++k) EXPECT_EQ(s.update(poor), D::stay) << "frame " << k;
  EXPECT_EQ(s.update(kNearP), D::stay);
  EXPECT_EQ(s.consecutivePoor(), 0);
  for (int k = 0; k < 9; ++k) EXPECT_EQ(s.update(poor), D::stay) << "frame " << k;
  EXPECT_EQ(s.update(poor), D::lost);
  EXPECT_TRUE(s.isLost());
  // Latched: good frames do not undo it.
  EXPECT_EQ(s.update(kC1), D::lost);
  EXPECT_EQ(s.update(kC1), D::lost);
  s.reset();
  EXPECT_FALSE(s.isLost());
  EXPECT_EQ(feed(s, {kC1, kC1}), (std::vector<D>{D::stay, D::switch_next}));
}

// A poor frame can still satisfy a criterion (C2 with two-view counts 7 > 5, 7 > 4): poor
// frames count towards lost but do not block switching until lost is declared.
TEST(Switching, PoorFramesCanStillSwitch) {
  KeySwitcher s;
  const MatchCounts poor_c2{.n_a_N_NN = 0, .n_P_a_N = 0, .n_a_NN = 7, .n_a_N = 5, .n_P_a = 4};
  EXPECT_EQ(feed(s, {poor_c2, poor_c2}), (std::vector<D>{D::stay, D::switch_next}));
  EXPECT_EQ(s.consecutivePoor(), 2);
}

TEST(Switching, NegativeCountsAreRejectedNamingTheField) {
  KeySwitcher s;
  try {
    (void)s.update({.n_a_N_NN = 3, .n_P_a_N = 2, .n_a_NN = -1});
    FAIL() << "accepted a negative count";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("n_a_NN"), std::string::npos) << e.what();
  }
  SwitchingParams p;
  p.consecutive = 0;
  EXPECT_THROW(KeySwitcher{p}, std::invalid_argument);
}

TEST(Switching, TakesItsThresholdsFromTheConfig) {
  core::NavigationConfig c;
  c.min_matches = 12;
  c.lost_after_frames = 4;
  c.switch_trial_frames = 5;
  c.end_approach = true;
  const SwitchingParams p = SwitchingParams::fromConfig(c);
  EXPECT_EQ(p.min_matches, 12);
  EXPECT_EQ(p.lost_after_frames, 4);
  EXPECT_EQ(p.consecutive, 2);
  EXPECT_EQ(p.trial_frames, 5);
  EXPECT_FALSE(p.end_at_last_key);
  c.end_approach = false;
  EXPECT_TRUE(SwitchingParams::fromConfig(c).end_at_last_key);
}

// With the end left to the caller (navigation.end_approach) the last key image as I_N only
// stops the switching; losses are still reported.
TEST(Switching, WithoutEndAtLastKeyTheLastSegmentStaysAndCanStillBeLost) {
  SwitchingParams p;
  p.end_at_last_key = false;
  p.lost_after_frames = 3;
  KeySwitcher s(p);
  MatchCounts last = kC1;
  last.has_NN = false;
  EXPECT_EQ(feed(s, {last, last, last}), (std::vector<D>{D::stay, D::stay, D::stay}));
  MatchCounts poor{.n_a_N_NN = 0, .n_P_a_N = 0, .n_a_NN = 0, .n_a_N = 2, .n_P_a = 1};
  poor.has_NN = false;
  EXPECT_EQ(feed(s, {poor, poor, poor}), (std::vector<D>{D::stay, D::stay, D::lost}));
}

// Provisional switches (trial_frames): the switching image had n(I_a, I_NN) = 30 with the
// key image that becomes I_N. A later image where that key image's matches fell below half
// of it, while the old I_N (now I_P) still matches more, takes the switch back; the image is
// then compared again and its second update reports stay.
constexpr MatchCounts kSwitching{.n_a_N_NN = 30, .n_P_a_N = 20, .n_a_NN = 30, .n_a_N = 45, .n_P_a = 25};
// After the switch: I_P is the old I_N (45 before), I_N the old I_NN (30 before).
constexpr MatchCounts kCollapsed{.n_a_N_NN = 2, .n_P_a_N = 5, .n_a_NN = 3, .n_a_N = 12, .n_P_a = 44};
constexpr MatchCounts kHolding{.n_a_N_NN = 10, .n_P_a_N = 25, .n_a_NN = 15, .n_a_N = 28, .n_P_a = 40};
constexpr MatchCounts kTrusted{.n_a_N_NN = 10, .n_P_a_N = 25, .n_a_NN = 15, .n_a_N = 41, .n_P_a = 40};

SwitchingParams onTrial(int frames) {
  SwitchingParams p;
  p.trial_frames = frames;
  return p;
}

TEST(SwitchingTrial, ASwitchWhoseNewINCollapsesIsTakenBack) {
  KeySwitcher s(onTrial(4));
  EXPECT_EQ(feed(s, {kSwitching, kSwitching}), (std::vector<D>{D::stay, D::switch_next}));
  EXPECT_TRUE(s.onTrial());
  EXPECT_EQ(feed(s, {kHolding, kCollapsed}), (std::vector<D>{D::stay, D::revert}));
  EXPECT_FALSE(s.onTrial());
  EXPECT_EQ(s.reverts(), 1);
  // The same image compared again with the old key images: nothing counted twice.
  EXPECT_EQ(s.update(kCollapsed), D::stay);
  EXPECT_EQ(s.consecutiveHits(), 0);
}

TEST(SwitchingTrial, ACollapseAfterTheTrialOrOfBothKeyImagesIsNotTakenBack) {
  {
    KeySwitcher s(onTrial(2));
    (void)feed(s, {kSwitching, kSwitching});
    EXPECT_EQ(feed(s, {kHolding, kHolding, kCollapsed}), (std::vector<D>{D::stay, D::stay, D::stay}));
  }
  {
    // Everything fell (a person in front of the camera): the old I_N is no better.
    KeySwitcher s(onTrial(4));
    (void)feed(s, {kSwitching, kSwitching});
    const MatchCounts both{.n_a_N_NN = 1, .n_P_a_N = 1, .n_a_NN = 3, .n_a_N = 9, .n_P_a = 8};
    EXPECT_EQ(s.update(both), D::stay);
  }
}

TEST(SwitchingTrial, ANewINThatMatchesAsWellAsTheOldIsTrusted) {
  KeySwitcher s(onTrial(6));
  (void)feed(s, {kSwitching, kSwitching});
  EXPECT_EQ(s.update(kTrusted), D::stay);
  EXPECT_FALSE(s.onTrial());
  EXPECT_EQ(s.update(kCollapsed), D::stay);
}

TEST(SwitchingTrial, WithoutATrialASwitchIsTrustedAtOnceAsThePaper) {
  KeySwitcher s;
  (void)feed(s, {kSwitching, kSwitching});
  EXPECT_FALSE(s.onTrial());
  EXPECT_EQ(s.update(kCollapsed), D::stay);
  SwitchingParams p;
  p.trial_frames = -1;
  EXPECT_THROW(KeySwitcher{p}, std::invalid_argument);
}

}  // namespace
}  // namespace linenav::map
