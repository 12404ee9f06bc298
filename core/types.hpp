// SPDX-License-Identifier: MIT
// Small value types shared across libraries. Everything is SI: metres, radians, seconds.
#pragma once

#include <array>
#include <cmath>
#include <numbers>

namespace linenav::core {

// Planar pose of the robot's rotation centre in a world or odometry frame.
struct Pose2 {
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;  // heading, rad, counter-clockwise from +x
};

// A unicycle command: forward speed and yaw rate.
struct VelocityCommand {
  double v = 0.0;      // m/s
  double omega = 0.0;  // rad/s
};

// Pinhole camera with OpenCV's radial-tangential distortion (k1 k2 p1 p2 k3).
struct Intrinsics {
  int width = 640;
  int height = 480;
  double fx = 0.0;
  double fy = 0.0;
  double cx = 0.0;
  double cy = 0.0;
  std::array<double, 5> distortion{0.0, 0.0, 0.0, 0.0, 0.0};

  [[nodiscard]] bool hasDistortion() const noexcept {
    for (double d : distortion) {
      if (d != 0.0) return true;
    }
    return false;
  }
  [[nodiscard]] bool valid() const noexcept { return width > 0 && height > 0 && fx > 0.0 && fy > 0.0; }
};

[[nodiscard]] inline double wrapAngle(double a) noexcept {
  return std::remainder(a, 2.0 * std::numbers::pi);
}

}  // namespace linenav::core
