// SPDX-License-Identifier: MIT
// The obstacle governor's wiring into the control stage; see obstacle_stage.hpp.
#include "linenav/pipeline/runtime/obstacle_stage.hpp"

#include <algorithm>
#include <stdexcept>

namespace linenav::pipeline {

control::ObstacleGeometry obstacleGeometry(const pioneer::ModelParams& model) {
  control::ObstacleGeometry g;
  const std::size_t n = std::min<std::size_t>(static_cast<std::size_t>(std::max(model.sonar_count, 0)),
                                              std::min(model.sonar.size(), pioneer::kStateSonar));
  g.sonar.reserve(n);
  for (std::size_t i = 0; i < n; ++i) g.sonar.push_back({model.sonar[i].x, model.sonar[i].y, model.sonar[i].heading});
  g.front_count = static_cast<std::size_t>(std::clamp(model.sonar_front_count, 0, static_cast<int>(n)));
  g.cone = model.sonar_cone_rad;
  g.max_range = model.sonar_max_range_m;
  g.length_front = model.length_front_m;
  g.half_width = model.width_m / 2.0;
  g.radius = model.radius_m;
  return g;
}

pioneer::ModelParams robotModel(const pioneer::RobotIdentity& robot) {
  return pioneer::modelFor(robot.robot_class, robot.subclass);
}

std::optional<std::string> obstacleRefusal(const core::ObstacleConfig& config, const pioneer::ModelParams& model) {
  if (!config.enabled) return std::nullopt;
  const control::ObstacleGeometry g = obstacleGeometry(model);
  if (!g.sonar.empty() && g.front_count > 0) return std::nullopt;
  return "obstacle.enabled = true: the robot model " + model.subclass +
         " has no front sonar for the obstacle governor; set obstacle.enabled: false to repeat without it";
}

std::optional<control::ObstacleGovernor> makeObstacleGovernor(const core::ObstacleConfig& config,
                                                              const pioneer::ModelParams& model) {
  if (!config.enabled) return std::nullopt;
  if (const std::optional<std::string> why = obstacleRefusal(config, model)) throw std::invalid_argument(*why);
  const control::ObstacleGovernorParams params = control::ObstacleGovernorParams::fromConfig(config);
  if (const std::optional<std::string> why = params.validate()) throw std::invalid_argument(*why);
  return std::optional<control::ObstacleGovernor>(std::in_place, params, obstacleGeometry(model));
}

control::ObstacleInput obstacleInput(const pioneer::RobotState& state, std::size_t sonar_count,
                                     core::Timestamp now) noexcept {
  const std::size_t n = std::min(sonar_count, pioneer::kStateSonar);
  control::ObstacleInput in;
  in.range_m = {state.sonar_m.data(), n};
  in.time = {state.sonar_time.data(), n};
  in.front_bumpers = state.front_bumpers;
  in.now = now;
  return in;
}

ObstacleStatusView obstacleView(const ObstaclePublished& p) {
  ObstacleStatusView v;
  v.present = true;
  v.state = p.enabled ? p.status.state : core::ObstacleState::disabled;
  v.reason = p.status.reason;
  v.transducer = p.status.transducer;
  v.nearest_range_m = p.status.nearest_range;
  v.nearest_gap_m = p.status.nearest_gap;
  v.blocked_s = p.status.blocked_s;
  v.clear_s = p.status.clear_s;
  v.resuming = p.status.resuming;
  v.speed_factor = p.status.speed_factor;
  v.readings = p.counters.readings;
  v.garbage_readings = p.counters.garbage_readings;
  v.blocks = p.counters.blocks;
  v.silent_blocks = p.counters.silent_blocks;
  v.rotations_refused = p.counters.rotations_refused;
  return v;
}

bool heldForObstacle(const ObstaclePublished& p, core::Timestamp now, core::Duration fresh) noexcept {
  if (!p.enabled || p.at == core::Timestamp{} || now - p.at > fresh) return false;
  switch (p.status.state) {
    case control::ObstacleState::slowing:
      return true;  // an echo within slow_distance in the swept corridor
    case control::ObstacleState::blocked:
      return p.status.reason == control::BlockReason::obstacle || p.status.reason == control::BlockReason::bumper;
    case control::ObstacleState::disabled:
    case control::ObstacleState::clear:
      return false;
  }
  return false;
}

}  // namespace linenav::pipeline
