// SPDX-License-Identifier: MIT
// Unicycle kinematics with acceleration limits; see kinematics.hpp.
#include "linenav/drivers/sim/kinematics.hpp"

#include <algorithm>
#include <cmath>

namespace linenav::sim {

namespace {

double approach(double current, double target, double max_step) noexcept {
  return current + std::clamp(target - current, -max_step, max_step);
}

}  // namespace

core::Pose2 integrateArc(const core::Pose2& from, double v, double omega, double dt) noexcept {
  core::Pose2 to = from;
  const double dtheta = omega * dt;
  if (std::abs(dtheta) < 1e-9) {
    // Straight line (the arc formula divides by omega); second-order term keeps it exact
    // enough for tiny rotations.
    const double mid = from.theta + 0.5 * dtheta;
    to.x += v * dt * std::cos(mid);
    to.y += v * dt * std::sin(mid);
  } else {
    const double r = v / omega;
    to.x += r * (std::sin(from.theta + dtheta) - std::sin(from.theta));
    to.y -= r * (std::cos(from.theta + dtheta) - std::cos(from.theta));
  }
  to.theta = core::wrapAngle(from.theta + dtheta);
  return to;
}

Unicycle::Unicycle(core::Pose2 start, UnicycleLimits limits) noexcept : pose_(start), limits_(limits) {}

void Unicycle::command(core::VelocityCommand target) noexcept {
  target_.v = std::clamp(target.v, -limits_.max_v, limits_.max_v);
  target_.omega = std::clamp(target.omega, -limits_.max_omega, limits_.max_omega);
}

void Unicycle::halt() noexcept {
  target_ = {};
  v_ = 0.0;
  omega_ = 0.0;
}

void Unicycle::step(double dt) noexcept {
  if (dt <= 0.0) return;
  const double v0 = v_;
  const double w0 = omega_;
  v_ = approach(v_, target_.v, limits_.accel * dt);
  omega_ = approach(omega_, target_.omega, limits_.rot_accel * dt);
  // Mean speeds over the step: exact for the linear ramp in v and omega to first order.
  const double v = 0.5 * (v0 + v_);
  const double w = 0.5 * (w0 + omega_);
  pose_ = integrateArc(pose_, v, w, dt);
  distance_ += std::abs(v) * dt;
}

}  // namespace linenav::sim
