// SPDX-License-Identifier: MIT
// The forward speed of the repeat phase and the final saturation of (v, omega).
//
// The paper keeps v constant and lowers it to a smaller constant while turning, turns being
// detected from the commanded omega (Sec. II-E). Here:
// - turning starts when |omega| > turn_omega and ends when |omega| < turn_omega_exit
//   (< turn_omega): the gap between the two is the hysteresis that keeps the target speed
//   from chattering when |omega| hovers around one threshold; and a turn lasts at least
//   turn_hold_s after |omega| last exceeded turn_omega, since in a bare corridor corner the
//   law's omega is noisy (a handful of lines) and dips below the exit threshold for a frame
//   or two while the robot is still turning (measured in the simulated corridor: the robot
//   sped up to v_straight half-way through the first turn and drove into its bare wall);
// - v follows its target (v_straight, v_turn, or 0 when stopping) at no more than
//   accel m/s^2, so speed changes are ramps;
// - a stop request either ramps v down to 0 (end of the map) or zeroes v and omega at once
//   (safety stops); while a stop is pending omega is 0, and once v reaches 0 the output stays
//   exactly zero until resume();
// - a speed limit set by the caller (limitSpeed, e.g. the Navigator slowing down before the
//   end of the route) caps the target the same way, so v ramps down to it at accel;
// - the output is clamped to |v| <= max_v and |omega| <= max_omega (each on its own: the
//   robot's yaw-rate limit is far above what the law commands, so the path curvature is
//   not worth preserving at the price of speed);
// - a non-finite omega is treated as a safety stop.
#pragma once

#include <limits>

#include "linenav/core/config.hpp"
#include "linenav/core/types.hpp"

namespace linenav::control {

struct SpeedProfileParams {
  double v_straight = 0.15;       // m/s
  double v_turn = 0.075;          // m/s, <= v_straight
  double turn_omega = 0.12;       // rad/s, |omega| above this starts a turn
  double turn_omega_exit = 0.06;  // rad/s, |omega| below this ends it; <= turn_omega (= : no hysteresis)
  double turn_hold_s = 3.0;       // s, a turn lasts at least this long after |omega| > turn_omega
  double accel = 0.3;             // m/s^2, both ways
  double max_v = 1.2;             // m/s
  double max_omega = 5.23;        // rad/s
  double max_dt = 0.5;            // s; a longer gap between updates counts as this long

  // From the config; turn_omega_exit = turn_exit_fraction * turn_omega.
  [[nodiscard]] static SpeedProfileParams fromConfig(const core::ControlConfig& c) noexcept;
};

enum class StopMode { ramp, immediate };

class SpeedProfile {
 public:
  // Throws std::invalid_argument naming the parameter at fault.
  explicit SpeedProfile(SpeedProfileParams params = {});

  // omega from the control law, dt the time since the previous update (s; <= 0 or
  // non-finite changes nothing). Returns the command to send. Starts from v = 0.
  [[nodiscard]] core::VelocityCommand update(double omega, double dt) noexcept;

  void requestStop(StopMode mode) noexcept;
  // Caps the target speed until changed (>= 0; +infinity = no limit, the default).
  void limitSpeed(double v_max) noexcept;
  [[nodiscard]] double speedLimit() const noexcept { return limit_; }
  // Clears a stop; v ramps up again from where it is.
  void resume() noexcept;

  [[nodiscard]] bool turning() const noexcept { return turning_; }
  [[nodiscard]] bool stopRequested() const noexcept { return stop_requested_; }
  // A stop was requested and the robot is commanded to stand still.
  [[nodiscard]] bool stopped() const noexcept { return stop_requested_ && v_ == 0.0; }
  [[nodiscard]] double v() const noexcept { return v_; }
  [[nodiscard]] const SpeedProfileParams& params() const noexcept { return params_; }

 private:
  SpeedProfileParams params_;
  double v_ = 0.0;
  bool turning_ = false;
  double since_turn_s_ = 0.0;  // since |omega| last exceeded turn_omega
  bool stop_requested_ = false;
  double limit_ = std::numeric_limits<double>::infinity();
};

}  // namespace linenav::control
