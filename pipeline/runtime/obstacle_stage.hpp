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
};

// The status snapshot's part.
[[nodiscard]] ObstacleStatusView obstacleView(const ObstaclePublished& p);

}  // namespace linenav::pipeline
