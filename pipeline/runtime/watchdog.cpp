// SPDX-License-Identifier: MIT
// Watchdog rules; see watchdog.hpp for their order.
#include "linenav/pipeline/runtime/watchdog.hpp"

#include <cstdio>

namespace linenav::pipeline {

namespace {

std::string seconds(core::Duration d) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.2f s", core::toSeconds(d));
  return buf;
}

}  // namespace

WatchdogVerdict judge(const WatchdogParams& params, const WatchdogInputs& in, core::Timestamp now) {
  WatchdogVerdict v;
  auto latch = [&v](FaultReason reason, std::string detail) {
    if (v.latch == FaultReason::none) {
      v.latch = reason;
      v.detail = std::move(detail);
    }
  };

  if (in.estop_requested) latch(FaultReason::operator_request, "emergency stop requested");
  if (in.robot_estop) latch(FaultReason::robot_estop, "robot reports its e-stop pressed");
  if (!in.robot_link_ok) latch(FaultReason::robot_link_lost, "no SIP from the robot within the link timeout");

  for (std::size_t i = 0; i < kStageCount; ++i) {
    if (!in.stage_running[i]) continue;
    const core::Duration age = now - in.heartbeat[i];
    if (age > params.stall) {
      v.healthy = false;
      latch(FaultReason::stage_stall,
            std::string(toString(static_cast<Stage>(i))) + " stage silent for " + seconds(age));
    }
  }

  if (in.camera_expected && now - in.last_frame > params.camera_lost_after) {
    latch(FaultReason::camera_lost, "no camera frame for " + seconds(now - in.last_frame));
  }
  if (in.consecutive_misses >= params.max_consecutive_misses) {
    latch(FaultReason::deadline_missed, std::to_string(in.consecutive_misses) + " deadlines missed in a row");
  }
  if (in.moving_mode && in.localization_lost) {
    const core::Duration lost_for = now - in.lost_since;
    if (lost_for >= params.lost_latch_after) {
      latch(FaultReason::localization_lost, "localization lost for " + seconds(lost_for));
    } else {
      v.hold = true;
    }
  }
  if (in.moving_mode && now - in.last_command_capture > params.deadline - params.hold_lead) {
    v.hold = true;
  }
  if (v.latch != FaultReason::none) v.hold = true;
  return v;
}

}  // namespace linenav::pipeline
