// SPDX-License-Identifier: MIT
// Test geometry for the control tests: 3D lines, their projection to (rho, theta) in
// normalized coordinates, planes through them, and the camera of a unicycle robot.
// World frame: x forward along the taught path, y left, z up. Camera frame: OpenCV
// (x right, y down, z forward), delta ahead of the rotation centre, at a height.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <optional>

#include "linenav/control/line_interaction.hpp"
#include "linenav/core/types.hpp"

namespace linenav::control::testing {

struct Line3 {
  Eigen::Vector3d P0;  // a point of the line
  Eigen::Vector3d d;   // its direction
};

// The image of a 3D line given in camera coordinates, or nothing when the line passes
// (nearly) through the camera centre. The normal of the interpretation plane n = P0 x d
// satisfies n . (x, y, 1) = 0 for the line's image points. Of the two equivalent
// parameterizations (rho, theta) and (-rho, theta + pi), the one with
// cos(theta - theta_ref) >= 0 is returned.
inline std::optional<ImageLine> project(const Line3& camera_line, double theta_ref = 0.0) {
  const Eigen::Vector3d n = camera_line.P0.cross(camera_line.d);
  const double norm_xy = std::hypot(n.x(), n.y());
  if (norm_xy < 1e-9 * n.norm() || norm_xy == 0.0) return std::nullopt;
  ImageLine l;
  l.theta = std::atan2(n.y(), n.x());
  l.rho = -n.z() / norm_xy;
  if (std::cos(l.theta - theta_ref) < 0.0) {
    l.theta += M_PI;
    l.rho = -l.rho;
  }
  l.theta = core::wrapAngle(l.theta);
  return l;
}

// A plane through the line whose normal is d x w (w not parallel to d); camera coordinates.
inline LineOnPlane planeThrough(const Line3& camera_line, const ImageLine& image, const Eigen::Vector3d& w) {
  const Eigen::Vector3d normal = camera_line.d.cross(w).normalized();
  LineOnPlane p;
  p.line = image;
  p.A = normal.x();
  p.B = normal.y();
  p.C = normal.z();
  p.D = -normal.dot(camera_line.P0);
  return p;
}

// Pose of a camera relative to the world: P_camera = R.transpose() * (P_world - centre).
struct CameraPose {
  Eigen::Matrix3d R;  // columns: the camera's x, y, z axes in world coordinates
  Eigen::Vector3d centre;
};

inline CameraPose robotCamera(const core::Pose2& robot, double delta, double height) {
  const double c = std::cos(robot.theta);
  const double s = std::sin(robot.theta);
  CameraPose cam;
  cam.R.col(0) = Eigen::Vector3d(s, -c, 0.0);      // right
  cam.R.col(1) = Eigen::Vector3d(0.0, 0.0, -1.0);  // down
  cam.R.col(2) = Eigen::Vector3d(c, s, 0.0);       // forward
  cam.centre = Eigen::Vector3d(robot.x + delta * c, robot.y + delta * s, height);
  return cam;
}

inline Line3 toCamera(const CameraPose& cam, const Line3& world_line) {
  return {cam.R.transpose() * (world_line.P0 - cam.centre), cam.R.transpose() * world_line.d};
}

}  // namespace linenav::control::testing
