// SPDX-License-Identifier: MIT
// Unicycle kinematics of a Pioneer 3DX, shared by the simulated world (ground truth for the
// renderer) and the simulated Pioneer (the pose it reports over ARCOS).
//
// The commanded (v, omega) is reached through acceleration limits and clamped to the
// robot's speed limits; between updates v and omega change linearly, and the pose is
// integrated exactly for the arc driven at each step's mean speeds.
#pragma once

#include "linenav/core/types.hpp"

namespace linenav::sim {

struct UnicycleLimits {
  double max_v = 1.2;                           // m/s
  double max_omega = 300.0 * 3.14159265358979 / 180.0;  // rad/s
  double accel = 0.3;                           // m/s^2
  double rot_accel = 100.0 * 3.14159265358979 / 180.0;  // rad/s^2
};

class Unicycle {
 public:
  explicit Unicycle(core::Pose2 start = {}, UnicycleLimits limits = {}) noexcept;

  // The target speeds; clamped to the limits.
  void command(core::VelocityCommand target) noexcept;
  // Stops at once (E_STOP: no ramp).
  void halt() noexcept;
  // Advances by dt seconds.
  void step(double dt) noexcept;

  [[nodiscard]] const core::Pose2& pose() const noexcept { return pose_; }
  [[nodiscard]] core::VelocityCommand velocity() const noexcept { return {v_, omega_}; }
  [[nodiscard]] core::VelocityCommand target() const noexcept { return target_; }
  [[nodiscard]] const UnicycleLimits& limits() const noexcept { return limits_; }
  // Distance driven so far (odometer), m.
  [[nodiscard]] double distance() const noexcept { return distance_; }
  void setPose(core::Pose2 pose) noexcept { pose_ = pose; }

 private:
  core::Pose2 pose_;
  UnicycleLimits limits_;
  core::VelocityCommand target_;
  double v_ = 0.0;
  double omega_ = 0.0;
  double distance_ = 0.0;
};

// Exact pose after driving at constant (v, omega) for dt from `from`.
[[nodiscard]] core::Pose2 integrateArc(const core::Pose2& from, double v, double omega, double dt) noexcept;

}  // namespace linenav::sim
