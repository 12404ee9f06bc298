// SPDX-License-Identifier: MIT
// Pure pursuit along a path; see pure_pursuit.hpp.
#include "linenav/drivers/sim/pure_pursuit.hpp"

#include <cmath>

namespace linenav::sim {

double pathSpeed(const Path& path, const PathDesc& speeds, const Path::Projection& projection) {
  return path.distanceToCorner(projection.along) < speeds.turn_zone ? speeds.turn_speed : speeds.speed;
}

core::VelocityCommand pursue(const Path& path, const PathDesc& speeds, const core::Pose2& pose,
                             const Path::Projection& projection, double lookahead) {
  return pursueAt(path, pose, projection, lookahead, pathSpeed(path, speeds, projection));
}

core::VelocityCommand pursueAt(const Path& path, const core::Pose2& pose, const Path::Projection& projection,
                               double lookahead, double v) {
  const double target_along = projection.along + lookahead;
  Eigen::Vector2d goal = path.pointAt(target_along);
  if (target_along > path.length()) {
    const auto& w = path.waypoints();
    const Eigen::Vector2d dir = (w.back() - w[w.size() - 2]).normalized();
    goal = w.back() + (target_along - path.length()) * dir;
  }
  const double alpha = core::wrapAngle(std::atan2(goal.y() - pose.y, goal.x() - pose.x) - pose.theta);
  if (std::abs(alpha) > 1.2) return {0.0, std::copysign(0.5, alpha)};
  return {v, 2.0 * v * std::sin(alpha) / lookahead};
}

std::optional<core::VelocityCommand> pursue(const Path& path, const PathDesc& speeds, const core::Pose2& pose,
                                            double lookahead) {
  const Path::Projection projection = path.project({pose.x, pose.y});
  if (path.length() - projection.along < kPathEndTolerance) return std::nullopt;
  return pursue(path, speeds, pose, projection, lookahead);
}

}  // namespace linenav::sim
