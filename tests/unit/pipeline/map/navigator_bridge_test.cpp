// SPDX-License-Identifier: MIT
// Navigator through a loss of localization in a turn (navigation.bridge_*): on crafted
// features (crafted_scene.hpp), frames of all 24 lines with the vertical ones shifted make
// the law turn; frames of 5 lines leave every key image below min_matches, and
// lost_after_frames of them in a row are a loss. While turning, the loss first rotates the
// robot in place (v = 0) on the averaged omega, bounded in angle and time, then stops it as
// lost; a view that matches again within the bound places it again and it drives on. The
// bridge takes its direction from the map (issue 19 point 4): the crafted turn is a right
// turn (omega < 0), and the map's key images turn right too (kRightTurn) unless a test says
// otherwise; a map turning the other way, or not at all, stops the robot instead.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "crafted_scene.hpp"
#include "linenav/pipeline/map/localizer.hpp"
#include "linenav/pipeline/map/navigator.hpp"

namespace linenav {
namespace {

using test::at;
using test::Scene;

constexpr double kDt = 0.05;
// Headings of the three key images: the taught path turns right by 0.9 rad over them.
const std::vector<double> kRightTurn{0.0, -0.45, -0.9};

// The crafted turn commands about 0.11 rad/s; a turn starts above turn_omega.
NavigatorOptions turningOptions() {
  NavigatorOptions o;
  o.control.turn_omega = 0.08;
  return o;
}

// Drives on the turning view until the speed profile is in its turn state.
double driveIntoTheTurn(Navigator& nav, const Scene& s, double& t) {
  const features::Features turning = s.view(0, 24, 40.0F);
  double omega = 0.0;
  for (int i = 0; i < 60; ++i, t += kDt) {
    const NavStep& st = nav.feed(turning, at(t));
    omega = st.command.omega;
  }
  EXPECT_EQ(nav.state(), NavState::navigating);
  return omega;
}

// Feeds the poor view until the switcher reports the loss; returns that frame's step.
NavStep loseTheMatches(Navigator& nav, const Scene& s, double& t) {
  const features::Features poor = s.view(0, 5);
  const int frames = nav.options().navigation.lost_after_frames;
  NavStep st;
  for (int i = 0; i < frames; ++i, t += kDt) st = nav.feed(poor, at(t));
  EXPECT_EQ(st.diag.decision, map::SwitchDecision::lost);
  return st;
}

TEST(NavigatorBridge, RotatesInPlaceForTheBoundThenStopsAsLost) {
  const Scene s;
  NavigatorOptions o = turningOptions();
  o.navigation.bridge_rad = 0.3;
  o.navigation.bridge_s = 10.0;
  Navigator nav(s.makeMap(kRightTurn), o);
  double t = 0.0;
  const double omega_turn = driveIntoTheTurn(nav, s, t);
  ASSERT_GT(std::abs(omega_turn), o.control.turn_omega) << "the crafted view must make the law turn";

  const NavStep first = loseTheMatches(nav, s, t);
  EXPECT_TRUE(first.diag.bridging);
  EXPECT_EQ(first.diag.state, NavState::navigating);
  EXPECT_EQ(first.command.v, 0.0);
  const double omega_bridge = first.command.omega;
  EXPECT_GT(omega_bridge * omega_turn, 0.0) << "the bridge continues the turn";
  EXPECT_EQ(first.diag.bridges, 1);

  const features::Features poor = s.view(0, 5);
  // Rotation commanded so far, each command lasting until the next frame.
  double turned = std::abs(omega_bridge) * kDt;
  bool lost = false;
  int frames = 0;
  for (; frames < 400 && !lost; ++frames, t += kDt) {
    const NavStep& st = nav.feed(poor, at(t));
    lost = st.diag.state == NavState::lost;
    if (lost) {
      EXPECT_EQ(st.command.v, 0.0);
      EXPECT_EQ(st.command.omega, 0.0);
      EXPECT_FALSE(st.diag.bridging);
    } else {
      ASSERT_TRUE(st.diag.bridging);
      EXPECT_EQ(st.command.v, 0.0);
      EXPECT_NEAR(st.command.omega, omega_bridge, 1e-12);
      EXPECT_NEAR(st.diag.bridge_rad, turned, 1e-9);  // what the commands so far turned
      turned += std::abs(st.command.omega) * kDt;
    }
  }
  ASSERT_TRUE(lost);
  // The rotation ended within one frame of the bound.
  EXPECT_LE(turned, o.navigation.bridge_rad + std::abs(omega_bridge) * kDt + 1e-9);
  EXPECT_GE(turned, o.navigation.bridge_rad - 1e-9);
  EXPECT_EQ(nav.last().diag.bridges_regained, 0);
  // Lost stays lost, stopped, while the view stays poor.
  for (int i = 0; i < 10; ++i, t += kDt) {
    const NavStep& st = nav.feed(poor, at(t));
    EXPECT_EQ(st.diag.state, NavState::lost);
    EXPECT_EQ(st.command.v, 0.0);
    EXPECT_EQ(st.command.omega, 0.0);
  }
}

TEST(NavigatorBridge, TheTimeBoundEndsASlowRotation) {
  const Scene s;
  NavigatorOptions o = turningOptions();
  o.navigation.bridge_rad = 3.0;
  o.navigation.bridge_s = 0.5;
  Navigator nav(s.makeMap(kRightTurn), o);
  double t = 0.0;
  (void)driveIntoTheTurn(nav, s, t);
  const NavStep first = loseTheMatches(nav, s, t);
  ASSERT_TRUE(first.diag.bridging);
  const features::Features poor = s.view(0, 5);
  int bridged = 0;
  while (nav.feed(poor, at(t)).diag.state != NavState::lost && bridged < 100) {
    ++bridged;
    t += kDt;
  }
  EXPECT_EQ(nav.state(), NavState::lost);
  EXPECT_GE(bridged, 8);  // 0.5 s at 20 fps, less the frames counted at the loss
  EXPECT_LE(bridged, 10);
}

TEST(NavigatorBridge, AViewThatMatchesAgainPlacesTheRobotAndItDrivesOn) {
  const Scene s;
  Navigator nav(s.makeMap(kRightTurn), turningOptions());
  double t = 0.0;
  (void)driveIntoTheTurn(nav, s, t);
  ASSERT_TRUE(loseTheMatches(nav, s, t).diag.bridging);
  const features::Features poor = s.view(0, 5);
  for (int i = 0; i < 5; ++i, t += kDt) ASSERT_TRUE(nav.feed(poor, at(t)).diag.bridging);
  // The full view again: the window search agrees on two frames, then the robot drives on.
  const features::Features full = s.view(0, 24, 10.0F);
  int frames = 0;
  while (nav.feed(full, at(t)).diag.bridging && frames < 5) {
    ++frames;
    t += kDt;
  }
  EXPECT_LE(frames, 2);
  EXPECT_EQ(nav.last().diag.bridges_regained, 1);
  EXPECT_EQ(nav.state(), NavState::navigating);
  double v = 0.0;
  for (int i = 0; i < 20; ++i, t += kDt) {
    const NavStep& st = nav.feed(full, at(t));
    EXPECT_EQ(st.diag.state, NavState::navigating);
    EXPECT_FALSE(st.diag.bridging);
    v = st.command.v;
  }
  EXPECT_GT(v, 0.0);
}

TEST(NavigatorBridge, AMapTurningTheOtherWayStopsTheRobotInsteadOfBridging) {
  const Scene s;
  Navigator nav(s.makeMap({0.0, 0.45, 0.9}), turningOptions());
  double t = 0.0;
  const double omega_turn = driveIntoTheTurn(nav, s, t);
  ASSERT_LT(omega_turn, 0.0);
  const NavStep st = loseTheMatches(nav, s, t);
  EXPECT_FALSE(st.diag.bridging);
  EXPECT_TRUE(st.diag.bridge_refused);
  EXPECT_GT(st.diag.bridge_taught_rad, 0.0);
  EXPECT_EQ(st.diag.state, NavState::lost);
  EXPECT_EQ(st.command.v, 0.0);
  EXPECT_EQ(st.command.omega, 0.0);
  EXPECT_EQ(st.diag.bridges, 0);
}

TEST(NavigatorBridge, AMapWithoutATurnThereIsNotBridged) {
  const Scene s;
  Navigator nav(s.makeMap({0.0, 0.02, 0.01}), turningOptions());
  double t = 0.0;
  (void)driveIntoTheTurn(nav, s, t);
  const NavStep st = loseTheMatches(nav, s, t);
  EXPECT_FALSE(st.diag.bridging);
  EXPECT_TRUE(st.diag.bridge_refused);
  EXPECT_EQ(st.diag.state, NavState::lost);
}

// The rotation never goes beyond the taught turn ahead, even when bridge_rad allows more.
TEST(NavigatorBridge, TheRotationIsBoundedByTheTaughtTurn) {
  const Scene s;
  NavigatorOptions o = turningOptions();
  o.navigation.bridge_rad = 3.0;
  o.navigation.bridge_s = 60.0;
  Navigator nav(s.makeMap({0.0, -0.1, -0.25}), o);
  double t = 0.0;
  (void)driveIntoTheTurn(nav, s, t);
  const NavStep first = loseTheMatches(nav, s, t);
  ASSERT_TRUE(first.diag.bridging);
  EXPECT_NEAR(first.diag.bridge_taught_rad, -0.25, 1e-9);
  const features::Features poor = s.view(0, 5);
  double turned = std::abs(first.command.omega) * kDt;
  for (int i = 0; i < 400 && nav.feed(poor, at(t)).diag.bridging; ++i, t += kDt) {
    turned += std::abs(nav.last().command.omega) * kDt;
  }
  EXPECT_EQ(nav.state(), NavState::lost);
  EXPECT_LE(turned, 0.25 + std::abs(first.command.omega) * kDt + 1e-9);
  EXPECT_GE(turned, 0.25 - 1e-9);
}

TEST(NavigatorBridge, ZeroBridgeStopsAtOnceAsThePaper) {
  const Scene s;
  NavigatorOptions o = turningOptions();
  o.navigation.bridge_rad = 0.0;
  Navigator nav(s.makeMap(kRightTurn), o);
  double t = 0.0;
  (void)driveIntoTheTurn(nav, s, t);
  const NavStep st = loseTheMatches(nav, s, t);
  EXPECT_FALSE(st.diag.bridging);
  EXPECT_EQ(st.diag.state, NavState::lost);
  EXPECT_EQ(st.command.v, 0.0);
  EXPECT_EQ(st.command.omega, 0.0);
}

TEST(NavigatorBridge, ALossOnAStraightStopsAtOnce) {
  const Scene s;
  Navigator nav(s.makeMap(kRightTurn), turningOptions());
  double t = 0.0;
  const features::Features straight = s.view(0, 24);
  for (int i = 0; i < 60; ++i, t += kDt) (void)nav.feed(straight, at(t));
  ASSERT_EQ(nav.state(), NavState::navigating);
  ASSERT_LT(std::abs(nav.last().command.omega), 0.06);
  const NavStep st = loseTheMatches(nav, s, t);
  EXPECT_FALSE(st.diag.bridging);
  EXPECT_EQ(st.diag.state, NavState::lost);
  EXPECT_EQ(st.command.omega, 0.0);
}

TEST(LocalizerWithin, OnlyTheKeyImagesOfTheWindowAreCompared) {
  const Scene s;
  const map::Map m = s.makeMap();
  map::Localizer localizer(m);
  const features::Features full = s.view(0, 24);
  const map::InitialResult r = localizer.initialWithin(full, 1, 2);
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.best, 1);  // the three key images are alike: ties go to the earlier one
  EXPECT_EQ(localizer.initialCounts()[0], 0);
  EXPECT_GE(localizer.initialCounts()[1], 20);
  EXPECT_FALSE(localizer.initialWithin(full, 5, 9).ok);  // beyond the map: nothing compared
  EXPECT_THROW((void)localizer.initialWithin(full, 2, 1), std::invalid_argument);
}

// The two-view fallback with I_NN's look-ahead (control.two_view_h2): key images whose
// vertical lines sit 0, 0 and 12 px right; min_three_view_lines above the 24 lines forces
// eq. (13). With two_view_h2 = w the law's omega is (1 - w) omega(I_N) + w omega(I_NN).
map::Map shiftedMap(const Scene& s) {
  map::Map m(s.K, map::MapParams{});
  const float shifts[3] = {0.0F, 0.0F, 12.0F};
  for (int k = 0; k < 3; ++k) {
    map::KeyImage key;
    key.frame = k;
    key.features = s.view(0, 24, shifts[k]);
    m.appendKeyImage(std::move(key));
  }
  return m;
}

TEST(NavigatorTwoView, TheFallbackBlendsInINNsOwnLaw) {
  const Scene s;
  NavigatorOptions alone;
  alone.control.min_three_view_lines = 100;
  alone.control.two_view_h2 = 0.0;
  NavigatorOptions blended = alone;
  blended.control.two_view_h2 = 0.4;
  Navigator a(shiftedMap(s), alone);
  Navigator b(shiftedMap(s), blended);
  const features::Features view = s.view(0, 24, 4.0F);
  double t = 0.0;
  for (int i = 0; i < 5; ++i, t += kDt) {
    const NavStep& sa = a.feed(view, at(t));
    const NavStep& sb = b.feed(view, at(t));
    if (sa.diag.state != NavState::navigating) continue;
    ASSERT_EQ(sb.diag.state, NavState::navigating);
    ASSERT_EQ(sa.diag.I_N, 1);
    EXPECT_FALSE(sa.diag.three_view);
    EXPECT_FALSE(sa.diag.two_view_NN);
    ASSERT_TRUE(sb.diag.two_view_NN);
    // I_NN's lines lie 8 px right of I_a's, I_N's 4 px left: opposite turns.
    EXPECT_LT(sa.diag.omega_law, 0.0);
    EXPECT_GT(sb.diag.omega_NN, 0.0);
    EXPECT_NEAR(sb.diag.omega_law, 0.6 * sa.diag.omega_law + 0.4 * sb.diag.omega_NN, 1e-12);
  }
  EXPECT_EQ(a.state(), NavState::navigating);
}

TEST(NavigatorBridge, BoundsOutsideTheirRangeAreRefused) {
  const Scene s;
  NavigatorOptions o;
  o.navigation.bridge_rad = -0.1;
  EXPECT_THROW(Navigator(s.makeMap(kRightTurn), o), std::invalid_argument);
  o.navigation.bridge_rad = 0.5;
  o.navigation.bridge_keys = 0;
  EXPECT_THROW(Navigator(s.makeMap(kRightTurn), o), std::invalid_argument);
}

}  // namespace
}  // namespace linenav
