// SPDX-License-Identifier: MIT
// Gamepad state -> (v, omega) for teach-mode teleoperation, with the safety rules:
// - motion only while the dead-man button (LB) is held AND the last report is younger
//   than `report_timeout` (200 ms): a silent or unplugged pad stops the robot;
// - the e-stop button (B) zeroes motion while held and each press is counted as an
//   emergency-stop request, which the daemon latches;
// - Start pressed while Back is held requests the release of a latched stop;
// - a disconnect stops at once and stays stopped until reports come again.
// Time is passed in (no clock inside), so the rules are tested with an injected clock.
//
// Sticks: left stick up/down drives v, right stick left/right turns (stick right = turn
// clockwise = negative omega). A dead zone around the centre, then linear to the maximum.
#pragma once

#include <cstdint>

#include "linenav/core/clock.hpp"
#include "linenav/core/types.hpp"
#include "linenav/drivers/usb/gamepad_report.hpp"

namespace linenav::usb {

struct TeleopConfig {
  double max_v = 0.3;       // m/s at full stick
  double max_omega = 0.6;   // rad/s at full stick
  double dead_zone = 0.12;  // fraction of stick travel ignored around the centre
  core::Duration report_timeout = std::chrono::milliseconds(200);
  std::uint32_t deadman = kLB;
  std::uint32_t estop = kB;
};

enum class TeleopReason {
  Moving,           // dead-man held, reports fresh (the command may still be zero)
  NoReport,         // nothing received yet
  DeadmanReleased,  // dead-man button not held
  ReportsStale,     // last report older than report_timeout
  EstopHeld,        // e-stop button held
  Disconnected,     // device unplugged / LIBUSB_ERROR_NO_DEVICE
};
[[nodiscard]] const char* name(TeleopReason reason);

struct TeleopOutput {
  core::VelocityCommand command;  // zero unless reason == Moving
  TeleopReason reason = TeleopReason::NoReport;
  std::uint64_t estop_requests = 0;    // presses of the e-stop button so far
  std::uint64_t release_requests = 0;  // Back+Start presses so far
  bool connected = false;
};

// Trivially copyable so a reader thread can publish it through a seqlock.
class Teleop {
 public:
  explicit Teleop(TeleopConfig config = {}) noexcept : config_(config) {}

  void onReport(const GamepadState& state, core::Timestamp received) noexcept;
  void onDisconnect() noexcept;

  [[nodiscard]] TeleopOutput output(core::Timestamp now) const noexcept;
  [[nodiscard]] const TeleopConfig& config() const noexcept { return config_; }

 private:
  TeleopConfig config_;
  GamepadState state_{};
  core::Timestamp last_report_{};
  bool have_report_ = false;
  bool connected_ = false;
  bool was_connected_ = false;
  std::uint64_t estop_requests_ = 0;
  std::uint64_t release_requests_ = 0;
};

// Stick deflection in [-1, 1] after the dead zone, rescaled to [-1, 1].
[[nodiscard]] double shapeAxis(double value, double dead_zone) noexcept;

}  // namespace linenav::usb
