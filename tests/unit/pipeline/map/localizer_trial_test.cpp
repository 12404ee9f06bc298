// SPDX-License-Identifier: MIT
// The localizer's provisional switch (navigation.switch_trial_frames, issue 19 point 3) on
// crafted features: key images of overlapping ranges of the crafted segments
// (crafted_scene.hpp), a view that switches from (0, 1, 2) to (1, 2, 3), then a view that
// shares half as many lines with the new I_N as the switching view did while the old I_N
// still matches more: the switch is taken back and that view is compared again with the key
// images before it.
#include <gtest/gtest.h>

#include "crafted_scene.hpp"
#include "linenav/pipeline/map/localizer.hpp"

namespace linenav::map {
namespace {

Map rangesMap(const test::Scene& s) {
  Map m(s.K, MapParams{});
  const int ranges[4][2] = {{0, 16}, {4, 20}, {8, 24}, {12, 24}};
  for (const auto& r : ranges) {
    KeyImage k;
    k.features = s.view(r[0], r[1]);
    m.appendKeyImage(std::move(k));
  }
  return m;
}

LocalizerParams withTrial(int frames) {
  LocalizerParams p;
  p.switching.trial_frames = frames;
  return p;
}

TEST(LocalizerTrial, ASwitchWhoseNewINCollapsesIsTakenBackAndTheViewComparedAgain) {
  const test::Scene s;
  const Map m = rangesMap(s);
  Localizer loc(m, withTrial(4));
  loc.place({0, 1, 2});
  // Lines 6..23: n(I_a, I_N, I_NN) = 12 > n(I_P, I_a, I_N) = 10 on two views: a switch.
  const features::Features ahead = s.view(6, 24);
  EXPECT_EQ(loc.successive(ahead).decision, SwitchDecision::stay);
  const SuccessiveResult sw = loc.successive(ahead);
  ASSERT_EQ(sw.decision, SwitchDecision::switch_next);
  EXPECT_EQ(sw.counts.n_a_NN, 16);
  EXPECT_EQ(loc.placement().I_N, 2);
  // Lines 4..11: 8 with the old I_N (now I_P), 4 with the new I_N, under half of 16.
  const SuccessiveResult back = loc.successive(s.view(4, 12));
  EXPECT_EQ(back.decision, SwitchDecision::revert);
  EXPECT_TRUE(back.reverted);
  EXPECT_EQ(back.used.I_P, 0);
  EXPECT_EQ(back.used.I_N, 1);
  EXPECT_EQ(back.used.I_NN, 2);
  EXPECT_EQ(loc.placement().I_N, 1);
  // Its counts and matches are the reverted placement's: lines 4..11 are all in key image 1.
  EXPECT_EQ(back.counts.n_a_N, 8);
  EXPECT_EQ(loc.matchesN().size(), 8U);
}

TEST(LocalizerTrial, WithoutATrialTheSameViewsKeepTheSwitchAsThePaper) {
  const test::Scene s;
  const Map m = rangesMap(s);
  Localizer loc(m, withTrial(0));
  loc.place({0, 1, 2});
  const features::Features ahead = s.view(6, 24);
  (void)loc.successive(ahead);
  ASSERT_EQ(loc.successive(ahead).decision, SwitchDecision::switch_next);
  const SuccessiveResult r = loc.successive(s.view(4, 12));
  EXPECT_EQ(r.decision, SwitchDecision::stay);
  EXPECT_FALSE(r.reverted);
  EXPECT_EQ(loc.placement().I_N, 2);
}

}  // namespace
}  // namespace linenav::map
