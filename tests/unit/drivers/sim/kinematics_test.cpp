// SPDX-License-Identifier: MIT
// Unicycle kinematics: known arcs integrate exactly; the accelerated unicycle respects the
// Pioneer 3DX limits.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "linenav/drivers/sim/kinematics.hpp"

namespace linenav::sim {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(IntegrateArc, QuarterCircleEndsOnTheCircle) {
  // v = 0.5 m/s, omega = pi/2 rad/s for 1 s: a quarter circle of radius 1/pi.
  const double r = 0.5 / (kPi / 2);
  const core::Pose2 end = integrateArc({0, 0, 0}, 0.5, kPi / 2, 1.0);
  EXPECT_NEAR(end.x, r, 1e-12);
  EXPECT_NEAR(end.y, r, 1e-12);
  EXPECT_NEAR(end.theta, kPi / 2, 1e-12);
}

TEST(IntegrateArc, SplittingAnArcChangesNothing) {
  const core::Pose2 start{1.0, -2.0, 0.3};
  const core::Pose2 once = integrateArc(start, 0.3, -0.7, 2.0);
  core::Pose2 steps = start;
  for (int i = 0; i < 200; ++i) steps = integrateArc(steps, 0.3, -0.7, 0.01);
  EXPECT_NEAR(once.x, steps.x, 1e-12);
  EXPECT_NEAR(once.y, steps.y, 1e-12);
  EXPECT_NEAR(once.theta, steps.theta, 1e-12);
}

TEST(IntegrateArc, FullCircleReturnsToStart) {
  const core::Pose2 start{2.0, 3.0, 1.0};
  const core::Pose2 end = integrateArc(start, 0.2, 0.4, 2 * kPi / 0.4);
  EXPECT_NEAR(end.x, start.x, 1e-12);
  EXPECT_NEAR(end.y, start.y, 1e-12);
  EXPECT_NEAR(core::wrapAngle(end.theta - start.theta), 0.0, 1e-12);
}

TEST(IntegrateArc, StraightLineAlongHeading) {
  const core::Pose2 end = integrateArc({1, 1, kPi / 4}, 0.15, 0.0, 10.0);
  EXPECT_NEAR(end.x, 1 + 1.5 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(end.y, 1 + 1.5 / std::sqrt(2.0), 1e-12);
}

TEST(Unicycle, RampsAtTheAccelerationLimitThenHoldsSpeed) {
  Unicycle u;
  u.command({0.3, 0.0});
  for (int i = 0; i < 50; ++i) u.step(0.01);  // 0.5 s at 0.3 m/s^2
  EXPECT_NEAR(u.velocity().v, 0.15, 1e-9);
  EXPECT_NEAR(u.pose().x, 0.5 * 0.3 * 0.25, 1e-9);  // s = a t^2 / 2
  for (int i = 0; i < 100; ++i) u.step(0.01);
  EXPECT_NEAR(u.velocity().v, 0.3, 1e-9);
}

TEST(Unicycle, ClampsCommandsToPioneerLimits) {
  Unicycle u;
  u.command({5.0, -20.0});
  EXPECT_DOUBLE_EQ(u.target().v, 1.2);
  EXPECT_NEAR(u.target().omega, -300.0 * kPi / 180.0, 1e-9);
}

TEST(Unicycle, ConstantSpeedsFollowTheExactArc) {
  Unicycle u({0, 0, 0}, {1.2, 5.0, 1e12, 1e12});  // effectively instant acceleration
  u.command({0.2, 0.5});
  u.step(1e-9);
  const core::Pose2 start = u.pose();
  for (int i = 0; i < 300; ++i) u.step(0.01);
  const core::Pose2 expected = integrateArc(start, 0.2, 0.5, 3.0);
  EXPECT_NEAR(u.pose().x, expected.x, 1e-9);
  EXPECT_NEAR(u.pose().y, expected.y, 1e-9);
  EXPECT_NEAR(u.distance(), 0.6, 1e-6);
}

TEST(Unicycle, HaltStopsAtOnce) {
  Unicycle u;
  u.command({0.5, 0.5});
  for (int i = 0; i < 100; ++i) u.step(0.01);
  u.halt();
  const core::Pose2 stopped = u.pose();
  u.step(0.1);
  EXPECT_DOUBLE_EQ(u.pose().x, stopped.x);
  EXPECT_DOUBLE_EQ(u.velocity().v, 0.0);
}

}  // namespace
}  // namespace linenav::sim
