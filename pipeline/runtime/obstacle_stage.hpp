// SPDX-License-Identifier: MIT
// The obstacle governor (control/obstacle_governor.hpp) in the repeat pipeline's control
// stage: its geometry from the model of the robot that answered (pioneer::modelFor of the
// class and subclass it named), its input from the robot's latest state (sonar ranges with
// their receive times, front bumpers), and what it publishes for status and the run log.
//
// Guarantees:
// - obstacleRefusal() is the one check of obstacle.enabled against the robot model: the
//   daemon refuses to start, and a pipeline refuses to be built, with its message.
// - obstacleInput() only points into the state it is given: no allocation, no copy.
#pragma once

#include <algorithm>
#include <cstdint>
#include <optional>
#include <string>

#include "linenav/control/obstacle_governor.hpp"
#include "linenav/core/config.hpp"
#include "linenav/drivers/pioneer/model.hpp"
#include "linenav/drivers/pioneer/robot.hpp"
#include "linenav/pipeline/runtime/status.hpp"

namespace linenav::pipeline {

// The robot's body and sonar ring as the governor takes them.
[[nodiscard]] control::ObstacleGeometry obstacleGeometry(const pioneer::ModelParams& model);

// The model of the robot that named itself so (pioneer::modelFor).
[[nodiscard]] pioneer::ModelParams robotModel(const pioneer::RobotIdentity& robot);

// Why a repeat with this config cannot run on a robot of this model ("obstacle.enabled =
// true: ..."), or nothing.
[[nodiscard]] std::optional<std::string> obstacleRefusal(const core::ObstacleConfig& config,
                                                         const pioneer::ModelParams& model);

// The governor for this robot, or nothing when obstacle.enabled is false. Throws
// std::invalid_argument with obstacleRefusal()'s or validate()'s message.
[[nodiscard]] std::optional<control::ObstacleGovernor> makeObstacleGovernor(const core::ObstacleConfig& config,
                                                                            const pioneer::ModelParams& model);

// The governor's view of `state` (spans into it: keep it alive for the update).
[[nodiscard]] control::ObstacleInput obstacleInput(const pioneer::RobotState& state, std::size_t sonar_count,
                                                   core::Timestamp now) noexcept;

// What the control stage publishes each cycle (seqlocked; trivially copyable).
struct ObstaclePublished {
  bool enabled = false;
  control::ObstacleStatus status;
  control::ObstacleCounters counters;
  core::Timestamp at{};  // when the governor ran
};

// A loss of localization with something in the robot's way (the loss-while-obstructed rule;
// RepeatPipeline's watchdog applies it). What stops or slows the robot may stand in the
// camera's view: a person in front hides most of the lines the key images share, and
// localization is lost because the view is blocked, not because the robot strayed. The robot
// is then stopped for a known, visible reason (the navigator commands zero while lost, and
// the governor would not let it drive into the person): a safe state that needs no operator.
// So:
//   - while the governor reports an echo in the swept corridor (slowing: within
//     slow_distance; blocked: before stop_distance) or a pressed bumper, published within
//     `fresh` (not silent sonar: that is a fault of its own), the loss does not count towards
//     the latch (pipeline.lost_latch_s; 0 still latches every loss at once); the status says
//     lost_while_obstructed;
//   - the loss counts from the moment nothing was in the way any more (after a block: the
//     way clear for obstacle.resume_delay_s): initial localization, which ran on every frame
//     meanwhile, must regain the route within lost_latch_s after that, or the latch trips as
//     for any loss. The robot never moves while lost (the navigator's command is zero until
//     initial_agreement frames agree on its place), so it never resumes blind.
[[nodiscard]] bool heldForObstacle(const ObstaclePublished& p, core::Timestamp now, core::Duration fresh) noexcept;
// The start of the current loss as the latch rule counts it: the later of the loss's first
// frame and the last moment something was in the robot's way (heldForObstacle).
[[nodiscard]] inline core::Timestamp lossClockStart(core::Timestamp lost_since, core::Timestamp last_held) noexcept {
  return std::max(lost_since, last_held);
}

// The status snapshot's part.
[[nodiscard]] ObstacleStatusView obstacleView(const ObstaclePublished& p);

}  // namespace linenav::pipeline
