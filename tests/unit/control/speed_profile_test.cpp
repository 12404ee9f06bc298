// SPDX-License-Identifier: MIT
// SpeedProfile: ramps at the acceleration limit, the turn speed with hysteresis, stops
// (ramped and immediate), saturation, and what it does with bad input.
#include "linenav/control/speed_profile.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <tuple>

#include "linenav/core/config.hpp"
#include "linenav/tests/support/configs.hpp"

namespace linenav::control {
namespace {

// Defaults: v_straight 0.15, v_turn 0.075, turn at |omega| > 0.12, back at < 0.06,
// accel 0.3 m/s^2.
TEST(SpeedProfile, RampsUpToVStraightAtTheAccelerationLimit) {
  SpeedProfile sp;
  double previous = 0.0;
  for (int k = 1; k <= 4; ++k) {
    const core::VelocityCommand c = sp.update(0.0, 0.1);
    EXPECT_NEAR(c.v, 0.03 * k, 1e-12) << "step " << k;  // 0.3 m/s^2 * 0.1 s per step
    EXPECT_LE(c.v - previous, 0.03 + 1e-12);
    previous = c.v;
  }
  EXPECT_NEAR(sp.update(0.0, 0.1).v, 0.15, 1e-12);
  for (int k = 0; k < 10; ++k) EXPECT_NEAR(sp.update(0.05, 0.1).v, 0.15, 1e-12);
  EXPECT_FALSE(sp.turning());
}

TEST(SpeedProfile, TurnLowersTheSpeedToVTurnAlongARamp) {
  SpeedProfileParams p;
  p.turn_hold_s = 0.25;
  SpeedProfile sp(p);
  for (int k = 0; k < 10; ++k) (void)sp.update(0.0, 0.1);
  core::VelocityCommand c = sp.update(0.3, 0.1);
  EXPECT_TRUE(sp.turning());
  EXPECT_NEAR(c.v, 0.12, 1e-12);
  EXPECT_DOUBLE_EQ(c.omega, 0.3);
  c = sp.update(0.3, 0.1);
  EXPECT_NEAR(c.v, 0.09, 1e-12);
  c = sp.update(0.3, 0.1);
  EXPECT_NEAR(c.v, 0.075, 1e-12);
  c = sp.update(-0.2, 0.1);  // turning the other way is turning too
  EXPECT_NEAR(c.v, 0.075, 1e-12);
  // Below the exit threshold the turn lasts turn_hold_s after the last |omega| > 0.12 ...
  c = sp.update(0.01, 0.1);
  EXPECT_TRUE(sp.turning());
  EXPECT_NEAR(c.v, 0.075, 1e-12);
  c = sp.update(0.01, 0.1);
  EXPECT_TRUE(sp.turning());
  // ... then it is straight again, ramping up.
  c = sp.update(0.01, 0.1);
  EXPECT_FALSE(sp.turning());
  EXPECT_NEAR(c.v, 0.105, 1e-12);
}

// In a bare corner the law's |omega| dips below the exit threshold for a second while the
// robot still turns; the profile keeps v_turn until |omega| stayed low for turn_hold_s (3 s).
TEST(SpeedProfile, TurnHoldsThroughBriefDipsOfOmega) {
  SpeedProfile sp;
  for (int k = 0; k < 10; ++k) (void)sp.update(0.0, 0.1);
  for (int k = 0; k < 10; ++k) (void)sp.update(0.2, 0.1);
  ASSERT_TRUE(sp.turning());
  for (int k = 0; k < 20; ++k) EXPECT_NEAR(sp.update(0.03, 0.1).v, 0.075, 1e-12) << "dip, step " << k;
  EXPECT_TRUE(sp.turning());
  (void)sp.update(0.2, 0.1);
  for (int k = 0; k < 29; ++k) (void)sp.update(0.03, 0.1);
  EXPECT_TRUE(sp.turning()) << "2.9 s after the last |omega| > turn_omega";
  for (int k = 0; k < 2; ++k) (void)sp.update(0.03, 0.1);
  EXPECT_FALSE(sp.turning()) << "3.1 s after the last |omega| > turn_omega";
}

// |omega| wandering between 0.08 and 0.16 crosses the 0.12 threshold on almost every frame;
// with the exit at 0.06 the profile enters the turn once and stays there.
TEST(SpeedProfile, HysteresisKeepsTheTurnStateFromChattering) {
  SpeedProfileParams p;
  p.turn_hold_s = 0.0;  // the hysteresis alone
  SpeedProfile sp(p);
  for (int k = 0; k < 10; ++k) (void)sp.update(0.0, 0.1);
  int transitions = 0;
  int crossings = 0;
  bool was_turning = sp.turning();
  double previous_omega = 0.0;
  for (int k = 0; k < 60; ++k) {
    const double omega = 0.12 + 0.04 * std::sin(1.3 * k);
    (void)sp.update(omega, 1.0 / 6.0);
    if (sp.turning() != was_turning) ++transitions;
    if ((omega > 0.12) != (previous_omega > 0.12)) ++crossings;
    was_turning = sp.turning();
    previous_omega = omega;
  }
  EXPECT_GT(crossings, 20);
  EXPECT_EQ(transitions, 1);
  EXPECT_NEAR(sp.v(), 0.075, 1e-12);
  (void)sp.update(0.05, 0.1);
  EXPECT_FALSE(sp.turning());
}

TEST(SpeedProfile, RampStopReachesZeroAndStaysUntilResumed) {
  SpeedProfile sp;
  for (int k = 0; k < 10; ++k) (void)sp.update(0.0, 0.1);
  sp.requestStop(StopMode::ramp);
  core::VelocityCommand c = sp.update(0.4, 0.1);
  EXPECT_NEAR(c.v, 0.12, 1e-12);
  EXPECT_EQ(c.omega, 0.0);
  EXPECT_FALSE(sp.stopped());
  for (int k = 0; k < 4; ++k) c = sp.update(0.4, 0.1);
  EXPECT_EQ(c.v, 0.0);
  EXPECT_EQ(c.omega, 0.0);
  EXPECT_TRUE(sp.stopped());
  for (int k = 0; k < 20; ++k) {
    c = sp.update(0.4, 0.1);
    EXPECT_EQ(c.v, 0.0);
    EXPECT_EQ(c.omega, 0.0);
  }
  sp.resume();
  c = sp.update(0.0, 0.1);
  EXPECT_NEAR(c.v, 0.03, 1e-12);
}

TEST(SpeedProfile, ImmediateStopZeroesAtOnce) {
  SpeedProfile sp;
  for (int k = 0; k < 10; ++k) (void)sp.update(0.0, 0.1);
  sp.requestStop(StopMode::immediate);
  const core::VelocityCommand c = sp.update(0.3, 0.1);
  EXPECT_EQ(c.v, 0.0);
  EXPECT_EQ(c.omega, 0.0);
  EXPECT_TRUE(sp.stopped());
}

TEST(SpeedProfile, SaturatesOmegaToTheRobotLimit) {
  SpeedProfileParams p;
  p.max_omega = 1.0;
  SpeedProfile sp(p);
  EXPECT_DOUBLE_EQ(sp.update(7.0, 0.1).omega, 1.0);
  EXPECT_DOUBLE_EQ(sp.update(-7.0, 0.1).omega, -1.0);
  EXPECT_DOUBLE_EQ(sp.update(0.5, 0.1).omega, 0.5);
}

TEST(SpeedProfile, NonFiniteOmegaStopsTheRobot) {
  SpeedProfile sp;
  for (int k = 0; k < 10; ++k) (void)sp.update(0.0, 0.1);
  const core::VelocityCommand c = sp.update(std::nan(""), 0.1);
  EXPECT_EQ(c.v, 0.0);
  EXPECT_EQ(c.omega, 0.0);
  EXPECT_TRUE(sp.stopped());
}

TEST(SpeedProfile, BadOrLongTimeStepsCannotJumpTheSpeed) {
  SpeedProfile sp;
  EXPECT_EQ(sp.update(0.0, -1.0).v, 0.0);
  EXPECT_EQ(sp.update(0.0, std::nan("")).v, 0.0);
  SpeedProfileParams p;
  p.accel = 0.1;
  p.max_dt = 0.5;
  SpeedProfile slow(p);
  EXPECT_NEAR(slow.update(0.0, 30.0).v, 0.05, 1e-12);  // 30 s counted as 0.5 s
}

TEST(SpeedProfile, RejectsInconsistentParametersNamingThem) {
  SpeedProfileParams p;
  p.v_turn = 0.2;  // above v_straight
  try {
    SpeedProfile sp(p);
    FAIL() << "accepted v_turn > v_straight";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("v_turn"), std::string::npos) << e.what();
  }
  p = {};
  p.turn_omega_exit = 0.2;  // above turn_omega: a turn would end before it starts
  EXPECT_THROW(SpeedProfile{p}, std::invalid_argument);
  p = {};
  p.accel = 0.0;
  EXPECT_THROW(SpeedProfile{p}, std::invalid_argument);
}

// The config's control section shapes the speed: read from YAML, v ramps at its accel to its
// v_straight, a turn (|omega| above its turn_omega) brings v down to its v_turn, and the
// output is clamped to its max_v and max_omega.
TEST(SpeedProfile, TheConfigsSpeedsAreTheOnesItDrives) {
  const core::DaemonConfig c = core::parseConfig(
      "control: {v_straight: 0.2, v_turn: 0.1, turn_omega: 0.2, accel: 0.5, max_v: 0.8, max_omega: 0.25}\n", "t.yaml");
  SpeedProfileParams p = SpeedProfileParams::fromConfig(c.control);
  p.turn_hold_s = 0.0;
  SpeedProfile sp(p);
  EXPECT_NEAR(sp.update(0.0, 0.1).v, 0.05, 1e-12);  // 0.5 m/s^2 for 0.1 s
  for (int k = 0; k < 10; ++k) (void)sp.update(0.0, 0.1);
  EXPECT_NEAR(sp.update(0.0, 0.1).v, 0.2, 1e-12);
  // 0.15 rad/s is below this turn_omega (0.2) though above the default's 0.12: no turn.
  EXPECT_NEAR(sp.update(0.15, 0.1).v, 0.2, 1e-12);
  EXPECT_FALSE(sp.turning());
  core::VelocityCommand turn{};
  for (int k = 0; k < 10; ++k) turn = sp.update(0.3, 0.1);
  EXPECT_TRUE(sp.turning());
  EXPECT_NEAR(turn.v, 0.1, 1e-12);
  EXPECT_DOUBLE_EQ(turn.omega, 0.25);  // clamped to this max_omega
  // Out of the turn below turn_omega_exit = turn_omega / 2 = 0.1.
  (void)sp.update(0.09, 0.1);
  EXPECT_FALSE(sp.turning());
}

// One set of defaults: a default-built profile is the shipped config's.
TEST(SpeedProfile, DefaultsAreTheShippedConfigs) {
  const auto speeds = [](const SpeedProfileParams& p) {
    return std::tuple(p.v_straight, p.v_turn, p.turn_omega, p.turn_omega_exit, p.accel, p.max_v, p.max_omega);
  };
  for (const core::DaemonConfig& c : test::shippedAndEmptyConfigs()) {
    EXPECT_EQ(speeds(SpeedProfileParams{}), speeds(SpeedProfileParams::fromConfig(c.control)));
  }
}

// The end of the route's limit (Navigator, navigation.end_slow_m): v ramps down to it at
// accel and stays there, above it again only once it is lifted; 0 stops, NaN counts as 0.
TEST(SpeedProfile, ASpeedLimitCapsTheTargetAndIsReachedByARamp) {
  SpeedProfileParams p;
  p.v_straight = 0.15;
  p.accel = 0.3;
  SpeedProfile s(p);
  EXPECT_TRUE(std::isinf(s.speedLimit()));
  for (int i = 0; i < 40; ++i) (void)s.update(0.0, 0.05);
  ASSERT_DOUBLE_EQ(s.v(), 0.15);
  s.limitSpeed(0.05);
  const core::VelocityCommand first = s.update(0.0, 0.05);
  EXPECT_NEAR(first.v, 0.15 - 0.3 * 0.05, 1e-12);  // a ramp, not a step
  for (int i = 0; i < 40; ++i) (void)s.update(0.0, 0.05);
  EXPECT_NEAR(s.v(), 0.05, 1e-12);
  s.limitSpeed(std::numeric_limits<double>::infinity());
  for (int i = 0; i < 40; ++i) (void)s.update(0.0, 0.05);
  EXPECT_NEAR(s.v(), 0.15, 1e-12);
  s.limitSpeed(std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(s.speedLimit(), 0.0);
  s.limitSpeed(-1.0);
  EXPECT_EQ(s.speedLimit(), 0.0);
  for (int i = 0; i < 40; ++i) (void)s.update(0.0, 0.05);
  EXPECT_EQ(s.v(), 0.0);
}

TEST(SpeedProfile, TakesItsParametersFromTheConfig) {
  core::ControlConfig c;
  c.v_straight = 0.2;
  c.v_turn = 0.1;
  c.turn_omega = 0.2;
  c.accel = 0.5;
  c.max_v = 0.8;
  c.max_omega = 2.0;
  const SpeedProfileParams p = SpeedProfileParams::fromConfig(c);
  EXPECT_EQ(p.v_straight, 0.2);
  EXPECT_EQ(p.v_turn, 0.1);
  EXPECT_EQ(p.turn_omega, 0.2);
  EXPECT_EQ(p.turn_omega_exit, 0.1);
  EXPECT_EQ(p.accel, 0.5);
  EXPECT_EQ(p.max_v, 0.8);
  EXPECT_EQ(p.max_omega, 2.0);
  EXPECT_NO_THROW(SpeedProfile{p});
}

}  // namespace
}  // namespace linenav::control
