// SPDX-License-Identifier: MIT
// Watchdog rules on an injected clock: each fault latches with the right reason, a missing
// command only holds, and precedence follows the documented order.
#include "linenav/pipeline/runtime/watchdog.hpp"

#include <gtest/gtest.h>

namespace linenav::pipeline {
namespace {

using namespace std::chrono_literals;

struct Fixture {
  WatchdogParams params;
  WatchdogInputs in;
  core::Timestamp t0 = core::fromNs(1'000'000'000'000);
  Fixture() {
    for (std::size_t i = 0; i < kStageCount; ++i) {
      in.stage_running[i] = true;
      in.heartbeat[i] = t0;
    }
    in.last_frame = t0;
    in.last_command_capture = t0;
    in.moving_mode = true;
    in.camera_expected = true;
  }
};

TEST(Watchdog, HealthyPipelineNeitherHoldsNorLatches) {
  Fixture f;
  const auto v = judge(f.params, f.in, f.t0 + 100ms);
  EXPECT_FALSE(v.hold);
  EXPECT_EQ(v.latch, FaultReason::none);
  EXPECT_TRUE(v.healthy);
}

TEST(Watchdog, NoFreshCommandWithinTheDeadlineHoldsWithoutLatching) {
  Fixture f;
  EXPECT_FALSE(judge(f.params, f.in, f.t0 + 166ms).hold);
  const auto v = judge(f.params, f.in, f.t0 + 167ms);
  EXPECT_TRUE(v.hold);
  EXPECT_EQ(v.latch, FaultReason::none);
  // Idle mode: the robot is not meant to move, so an old command is no reason to hold.
  f.in.moving_mode = false;
  for (auto& h : f.in.heartbeat) h = f.t0 + 10s;
  f.in.last_frame = f.t0 + 10s;
  const auto idle = judge(f.params, f.in, f.t0 + 10s);
  EXPECT_FALSE(idle.hold);
  EXPECT_EQ(idle.latch, FaultReason::none);
}

TEST(Watchdog, HoldIsOrderedHoldLeadBeforeTheDeadlineSoTheStopIsOnTheWireByIt) {
  Fixture f;
  f.params.hold_lead = 30ms;
  EXPECT_FALSE(judge(f.params, f.in, f.t0 + 136ms).hold);
  EXPECT_TRUE(judge(f.params, f.in, f.t0 + 137ms).hold);
}

TEST(Watchdog, StalledStageLatchesAndIsUnhealthy) {
  Fixture f;
  f.in.heartbeat[static_cast<std::size_t>(Stage::match)] = f.t0 - 520ms;
  f.in.last_command_capture = f.t0;
  const auto v = judge(f.params, f.in, f.t0);
  EXPECT_EQ(v.latch, FaultReason::stage_stall);
  EXPECT_EQ(v.detail, "match stage silent for 0.52 s");
  EXPECT_TRUE(v.hold);
  EXPECT_FALSE(v.healthy);
  // A stage that is not running is not judged.
  f.in.stage_running[static_cast<std::size_t>(Stage::match)] = false;
  EXPECT_EQ(judge(f.params, f.in, f.t0).latch, FaultReason::none);
}

TEST(Watchdog, CameraSilenceLatchesCameraLost) {
  Fixture f;
  for (auto& h : f.in.heartbeat) h = f.t0 + 1100ms;
  f.in.last_command_capture = f.t0 + 1100ms;
  const auto v = judge(f.params, f.in, f.t0 + 1100ms);
  EXPECT_EQ(v.latch, FaultReason::camera_lost);
  EXPECT_EQ(v.detail, "no camera frame for 1.10 s");
  EXPECT_TRUE(v.healthy);  // the pipeline itself is alive
}

TEST(Watchdog, PersistentMissesLatchDeadlineMissed) {
  Fixture f;
  f.in.consecutive_misses = 2;
  EXPECT_EQ(judge(f.params, f.in, f.t0).latch, FaultReason::none);
  f.in.consecutive_misses = 3;
  const auto v = judge(f.params, f.in, f.t0);
  EXPECT_EQ(v.latch, FaultReason::deadline_missed);
  EXPECT_EQ(v.detail, "3 deadlines missed in a row");
}

TEST(Watchdog, RobotLinkLossEstopAndLocalizationLatch) {
  Fixture f;
  f.in.robot_link_ok = false;
  EXPECT_EQ(judge(f.params, f.in, f.t0).latch, FaultReason::robot_link_lost);
  f.in.robot_link_ok = true;
  f.in.robot_estop = true;
  EXPECT_EQ(judge(f.params, f.in, f.t0).latch, FaultReason::robot_estop);
  f.in.robot_estop = false;
  f.in.localization_lost = true;
  EXPECT_EQ(judge(f.params, f.in, f.t0).latch, FaultReason::localization_lost);
  f.in.moving_mode = false;  // lost localization only matters while moving
  EXPECT_EQ(judge(f.params, f.in, f.t0).latch, FaultReason::none);
}

TEST(Watchdog, ALossShorterThanTheLatchTimeHoldsAndALongerOneLatches) {
  Fixture f;
  f.params.lost_latch_after = 1s;
  f.in.localization_lost = true;
  f.in.lost_since = f.t0;
  // The stages and the camera stay alive and fresh commands keep coming (zero while lost).
  const auto at = [&f](core::Timestamp now) {
    for (std::size_t i = 0; i < kStageCount; ++i) f.in.heartbeat[i] = now;
    f.in.last_frame = now;
    f.in.last_command_capture = now - 30ms;
    return judge(f.params, f.in, now);
  };
  const auto early = at(f.t0 + 999ms);
  EXPECT_EQ(early.latch, FaultReason::none);
  EXPECT_TRUE(early.hold) << "the robot stands while initial localization runs";
  const auto late = at(f.t0 + 1s);
  EXPECT_EQ(late.latch, FaultReason::localization_lost);
  EXPECT_EQ(late.detail, "localization lost for 1.00 s");
  f.in.localization_lost = false;  // regained: neither hold nor latch
  const auto regained = at(f.t0 + 1s);
  EXPECT_EQ(regained.latch, FaultReason::none);
  EXPECT_FALSE(regained.hold);
}

TEST(Watchdog, OperatorRequestTakesPrecedence) {
  Fixture f;
  f.in.estop_requested = true;
  f.in.robot_link_ok = false;
  f.in.consecutive_misses = 10;
  const auto v = judge(f.params, f.in, f.t0);
  EXPECT_EQ(v.latch, FaultReason::operator_request);
  EXPECT_TRUE(v.hold);
}

}  // namespace
}  // namespace linenav::pipeline
