// SPDX-License-Identifier: MIT
// The one vocabulary of why the robot was stopped, from the watchdog's verdict through the
// e-stop latch and its file in state.dir to the status JSON and `linenavctl status`. Each
// reason keeps its own name all the way: nothing maps two causes onto one.
//
// No dependency beyond the standard library, so clients (linenavctl) can use it.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

namespace linenav::pipeline {

enum class FaultReason : std::uint8_t {
  none,
  operator_request,   // linenavctl estop, the gamepad's e-stop button
  robot_estop,        // the robot reports its own e-stop pressed
  robot_link_lost,    // no SIP within robot.link_timeout_s, or the port closed
  stage_stall,        // a pipeline stage silent for pipeline.stall_s
  camera_lost,        // no frame for camera.lost_after_s
  deadline_missed,    // pipeline.max_consecutive_misses late commands in a row
  localization_lost,  // lost for pipeline.lost_latch_s while driving
  end_of_map,
  unclean_restart,  // the daemon ended while the robot was commanded to move
  unknown,          // a latch file that cannot be read: treated as latched
};

// The name in status JSON and in state.dir/estop.json, e.g. "stage_stall".
[[nodiscard]] const char* toString(FaultReason r) noexcept;
// The inverse; nullopt for a name that is not a reason.
[[nodiscard]] std::optional<FaultReason> faultReasonFromString(std::string_view name) noexcept;

}  // namespace linenav::pipeline
