// SPDX-License-Identifier: MIT
// The dead-man / staleness / e-stop rules with an injected clock.
#include "linenav/drivers/usb/teleop.hpp"

#include <gtest/gtest.h>

namespace linenav::usb {
namespace {

using namespace std::chrono_literals;

const core::Timestamp t0 = core::Timestamp{} + 100s;

GamepadState pad(std::uint32_t buttons, double ly = 0.0, double rx = 0.0) {
  GamepadState s;
  s.buttons = buttons;
  s.ly = ly;
  s.rx = rx;
  return s;
}

TEST(Teleop, SticksDriveOnlyWhileTheDeadmanIsHeld) {
  Teleop t;  // max_v 0.3, max_omega 0.6, dead zone 0.12
  t.onReport(pad(0, 1.0, 0.0), t0);
  TeleopOutput o = t.output(t0 + 10ms);
  EXPECT_EQ(o.reason, TeleopReason::DeadmanReleased);
  EXPECT_EQ(o.command.v, 0.0);

  t.onReport(pad(kLB, 1.0, 0.5), t0 + 20ms);
  o = t.output(t0 + 30ms);
  EXPECT_EQ(o.reason, TeleopReason::Moving);
  EXPECT_DOUBLE_EQ(o.command.v, 0.3);
  EXPECT_NEAR(o.command.omega, -0.6 * (0.5 - 0.12) / 0.88, 1e-12);  // stick right turns clockwise

  t.onReport(pad(0, 1.0, 0.5), t0 + 40ms);
  o = t.output(t0 + 41ms);
  EXPECT_EQ(o.reason, TeleopReason::DeadmanReleased);
  EXPECT_EQ(o.command.v, 0.0);
  EXPECT_EQ(o.command.omega, 0.0);
}

TEST(Teleop, ReportsOlderThan200msStopTheRobot) {
  Teleop t;
  t.onReport(pad(kLB, -0.5, 0.0), t0);
  EXPECT_EQ(t.output(t0 + 199ms).reason, TeleopReason::Moving);
  EXPECT_LT(t.output(t0 + 199ms).command.v, 0.0);
  EXPECT_EQ(t.output(t0 + 200ms).reason, TeleopReason::Moving);
  const TeleopOutput late = t.output(t0 + 201ms);
  EXPECT_EQ(late.reason, TeleopReason::ReportsStale);
  EXPECT_EQ(late.command.v, 0.0);
  // A fresh report brings motion back.
  t.onReport(pad(kLB, -0.5, 0.0), t0 + 300ms);
  EXPECT_EQ(t.output(t0 + 310ms).reason, TeleopReason::Moving);
}

TEST(Teleop, DeadZoneSwallowsStickNoise) {
  Teleop t;
  t.onReport(pad(kLB, 0.1, -0.11), t0);
  const TeleopOutput o = t.output(t0);
  EXPECT_EQ(o.reason, TeleopReason::Moving);
  EXPECT_EQ(o.command.v, 0.0);
  EXPECT_EQ(o.command.omega, 0.0);
  EXPECT_DOUBLE_EQ(shapeAxis(-1.0, 0.12), -1.0);
  EXPECT_DOUBLE_EQ(shapeAxis(0.56, 0.12), 0.5);
  EXPECT_DOUBLE_EQ(shapeAxis(3.0, 0.12), 1.0);
}

TEST(Teleop, EstopButtonCountsEachPressAndHoldsTheRobot) {
  Teleop t;
  t.onReport(pad(kLB, 1.0), t0);
  EXPECT_EQ(t.output(t0).estop_requests, 0U);
  t.onReport(pad(kLB | kB, 1.0), t0 + 10ms);
  TeleopOutput o = t.output(t0 + 10ms);
  EXPECT_EQ(o.reason, TeleopReason::EstopHeld);
  EXPECT_EQ(o.command.v, 0.0);
  EXPECT_EQ(o.estop_requests, 1U);
  t.onReport(pad(kLB | kB, 1.0), t0 + 20ms);  // still held: the same press
  EXPECT_EQ(t.output(t0 + 20ms).estop_requests, 1U);
  t.onReport(pad(kLB, 1.0), t0 + 30ms);
  t.onReport(pad(kB), t0 + 40ms);  // pressed again, even without the dead-man
  EXPECT_EQ(t.output(t0 + 40ms).estop_requests, 2U);
  // The first report seen already holding the button is a press too.
  Teleop fresh;
  fresh.onReport(pad(kB), t0);
  EXPECT_EQ(fresh.output(t0).estop_requests, 1U);
}

TEST(Teleop, ReleaseNeedsStartWhileBackIsHeld) {
  Teleop t;
  t.onReport(pad(kStart), t0);
  EXPECT_EQ(t.output(t0).release_requests, 0U);
  t.onReport(pad(kBack), t0 + 10ms);
  t.onReport(pad(kBack | kStart), t0 + 20ms);
  EXPECT_EQ(t.output(t0 + 20ms).release_requests, 1U);
  EXPECT_EQ(t.output(t0 + 20ms).estop_requests, 0U);
}

TEST(Teleop, DisconnectStopsAtOnceUntilReportsReturn) {
  Teleop t;
  EXPECT_EQ(t.output(t0).reason, TeleopReason::NoReport);
  t.onReport(pad(kLB, 1.0), t0);
  EXPECT_EQ(t.output(t0 + 1ms).reason, TeleopReason::Moving);
  t.onDisconnect();
  const TeleopOutput o = t.output(t0 + 1ms);  // same instant: no 200 ms grace
  EXPECT_EQ(o.reason, TeleopReason::Disconnected);
  EXPECT_FALSE(o.connected);
  EXPECT_EQ(o.command.v, 0.0);
  t.onReport(pad(kLB, 1.0), t0 + 5ms);
  EXPECT_EQ(t.output(t0 + 6ms).reason, TeleopReason::Moving);
}

}  // namespace
}  // namespace linenav::usb
