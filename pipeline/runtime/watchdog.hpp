// SPDX-License-Identifier: MIT
// The deadline watchdog's judgement as pure logic: given what the pipeline reports (stage
// heartbeats, the age of the last command, deadline misses, camera, robot link, localization,
// e-stop requests) at a time `now`, decide whether to hold the robot (zero velocity, not
// latched), to latch an emergency stop (with its reason), and whether the pipeline is healthy
// (what systemd's WATCHDOG=1 reports). The watchdog thread gathers the inputs at 100 Hz and
// acts on the verdict; keeping the rules here makes them testable with an injected clock.
//
// Rules, in order of precedence (the first latch reason found is the one recorded):
//   operator e-stop request  -> latch operator_request
//   robot's own e-stop flag  -> latch robot_estop
//   robot link lost          -> latch robot_link_lost
//   a stage heartbeat older than stall  -> latch stage_stall (unhealthy)
//   no camera frame for camera_lost_after -> latch camera_lost
//   consecutive deadline misses >= max    -> latch deadline_missed
//   localization lost for lost_latch_after (moving modes), not regained by a frame tracked
//                                          with a usable control law -> latch localization_lost
//   localization lost for less             -> hold (no latch): initial localization runs on
//                                             every frame and may regain the path, as in
//                                             the offline loop; the robot stands meanwhile
//   no fresh command within the deadline (less hold_lead) while moving -> hold (no latch)
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "linenav/core/clock.hpp"
#include "linenav/pipeline/runtime/fault.hpp"
#include "linenav/pipeline/runtime/stage.hpp"

namespace linenav::pipeline {

struct WatchdogParams {
  core::Duration deadline = core::fromSeconds(1.0 / 6.0);
  core::Duration stall = core::fromSeconds(0.5);
  core::Duration camera_lost_after = core::fromSeconds(1.0);
  int max_consecutive_misses = 3;
  // The hold is ordered this long before the deadline passes, so that the zero velocity is
  // on the wire by the deadline: it covers the watchdog's period, the driver's send cycle
  // and scheduling delays (the pipeline uses two watchdog periods + 10 ms).
  core::Duration hold_lead = core::Duration::zero();
  // A loss of localization not regained within this long latches; zero latches at once.
  core::Duration lost_latch_after = core::Duration::zero();
};

struct WatchdogInputs {
  std::array<core::Timestamp, kStageCount> heartbeat{};  // last beat of each stage
  std::array<bool, kStageCount> stage_running{};         // only running stages are checked
  core::Timestamp last_frame{};              // last frame delivered by the camera
  core::Timestamp last_command_capture{};    // capture time of the frame behind the last command sent
  bool moving_mode = false;                  // teach or repeat: the robot is meant to move
  bool camera_expected = false;              // a camera stage is running
  int consecutive_misses = 0;
  bool robot_link_ok = true;
  bool robot_estop = false;                  // the robot's own e-stop / stop button
  bool localization_lost = false;
  core::Timestamp lost_since{};              // first frame of the current loss
  bool estop_requested = false;              // linenavctl estop, gamepad button
};

struct WatchdogVerdict {
  bool hold = false;                  // send zero velocity now
  FaultReason latch = FaultReason::none;  // latch an emergency stop for this reason
  std::string detail;                 // one line for status and logs, e.g. "match silent 0.52 s"
  bool healthy = true;                // every running stage is alive
};

[[nodiscard]] WatchdogVerdict judge(const WatchdogParams& params, const WatchdogInputs& in, core::Timestamp now);

}  // namespace linenav::pipeline
