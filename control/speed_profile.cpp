// SPDX-License-Identifier: MIT
// See speed_profile.hpp.
#include "linenav/control/speed_profile.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace linenav::control {
namespace {

void require(bool ok, const char* name, double value, const char* expected) {
  if (!ok) {
    throw std::invalid_argument(std::string("SpeedProfileParams: ") + name + " = " + std::to_string(value) + ": " +
                                expected);
  }
}

}  // namespace

SpeedProfileParams SpeedProfileParams::fromConfig(const core::ControlConfig& c) noexcept {
  SpeedProfileParams p;
  p.v_straight = c.v_straight;
  p.v_turn = c.v_turn;
  p.turn_omega = c.turn_omega;
  p.turn_omega_exit = c.turn_exit_fraction * c.turn_omega;
  p.turn_hold_s = c.turn_hold_s;
  p.accel = c.accel;
  p.max_v = c.max_v;
  p.max_omega = c.max_omega;
  return p;
}

SpeedProfile::SpeedProfile(SpeedProfileParams params) : params_(params) {
  const SpeedProfileParams& p = params_;
  require(std::isfinite(p.max_v) && p.max_v > 0.0, "max_v", p.max_v, "must be > 0");
  require(std::isfinite(p.max_omega) && p.max_omega > 0.0, "max_omega", p.max_omega, "must be > 0");
  require(p.v_straight >= 0.0 && p.v_straight <= p.max_v, "v_straight", p.v_straight, "must be in [0, max_v]");
  require(p.v_turn >= 0.0 && p.v_turn <= p.v_straight, "v_turn", p.v_turn, "must be in [0, v_straight]");
  require(std::isfinite(p.turn_omega) && p.turn_omega > 0.0, "turn_omega", p.turn_omega, "must be > 0");
  require(p.turn_omega_exit >= 0.0 && p.turn_omega_exit <= p.turn_omega, "turn_omega_exit", p.turn_omega_exit,
          "must be in [0, turn_omega]");
  require(std::isfinite(p.accel) && p.accel > 0.0, "accel", p.accel, "must be > 0");
  require(std::isfinite(p.turn_hold_s) && p.turn_hold_s >= 0.0, "turn_hold_s", p.turn_hold_s, "must be >= 0");
  require(std::isfinite(p.max_dt) && p.max_dt > 0.0, "max_dt", p.max_dt, "must be > 0");
}

core::VelocityCommand SpeedProfile::update(double omega, double dt) noexcept {
  if (!std::isfinite(omega)) requestStop(StopMode::immediate);
  const double step = std::isfinite(dt) && dt > 0.0 ? std::min(dt, params_.max_dt) : 0.0;

  const double magnitude = std::abs(omega);
  since_turn_s_ += step;
  if (magnitude > params_.turn_omega) {
    turning_ = true;
    since_turn_s_ = 0.0;
  } else if (turning_ && magnitude < params_.turn_omega_exit && since_turn_s_ >= params_.turn_hold_s) {
    turning_ = false;
  }

  const double target = stop_requested_ ? 0.0 : std::min(turning_ ? params_.v_turn : params_.v_straight, limit_);
  const double dv_max = params_.accel * step;
  v_ = std::clamp(target, v_ - dv_max, v_ + dv_max);
  v_ = std::clamp(v_, -params_.max_v, params_.max_v);

  core::VelocityCommand out;
  out.v = v_;
  out.omega = stop_requested_ ? 0.0 : std::clamp(omega, -params_.max_omega, params_.max_omega);
  return out;
}

void SpeedProfile::requestStop(StopMode mode) noexcept {
  stop_requested_ = true;
  if (mode == StopMode::immediate) v_ = 0.0;
}

void SpeedProfile::limitSpeed(double v_max) noexcept {
  limit_ = std::isnan(v_max) ? 0.0 : std::max(v_max, 0.0);
}

void SpeedProfile::resume() noexcept {
  stop_requested_ = false;
}

}  // namespace linenav::control
