// SPDX-License-Identifier: MIT
// Dead-man, staleness and e-stop rules for gamepad teleoperation.
#include "linenav/drivers/usb/teleop.hpp"

#include <algorithm>
#include <cmath>

#include "linenav/core/enum_names.hpp"

namespace linenav::usb {

namespace {
constexpr core::EnumNames<TeleopReason, 6> kTeleopReasonNames{
    {"moving", "no report yet", "dead-man released", "reports stale", "e-stop held", "disconnected"}};
static_assert(kTeleopReasonNames.size() == static_cast<std::size_t>(TeleopReason::Disconnected) + 1);
}  // namespace

const char* name(TeleopReason reason) {
  return kTeleopReasonNames.name(reason);
}

double shapeAxis(double value, double dead_zone) noexcept {
  if (!std::isfinite(value)) return 0.0;
  const double v = std::clamp(value, -1.0, 1.0);
  const double mag = std::abs(v);
  if (mag <= dead_zone) return 0.0;
  return std::copysign((mag - dead_zone) / (1.0 - dead_zone), v);
}

void Teleop::onReport(const GamepadState& state, core::Timestamp received) noexcept {
  const std::uint32_t pressed = state.buttons & ~(have_report_ ? state_.buttons : 0u);
  if (pressed & config_.estop) ++estop_requests_;
  if ((pressed & kStart) && state.held(kBack)) ++release_requests_;
  state_ = state;
  last_report_ = received;
  have_report_ = true;
  connected_ = true;
  was_connected_ = true;
}

void Teleop::onDisconnect() noexcept {
  connected_ = false;
  have_report_ = false;
  state_ = GamepadState{};
}

TeleopOutput Teleop::output(core::Timestamp now) const noexcept {
  TeleopOutput out;
  out.estop_requests = estop_requests_;
  out.release_requests = release_requests_;
  out.connected = connected_;
  if (!connected_) {
    out.reason = was_connected_ ? TeleopReason::Disconnected : TeleopReason::NoReport;
    return out;
  }
  if (!have_report_) {
    out.reason = TeleopReason::NoReport;
  } else if ((state_.buttons & config_.estop) != 0) {
    out.reason = TeleopReason::EstopHeld;
  } else if (now - last_report_ > config_.report_timeout) {  // a report newer than `now` is fresh
    out.reason = TeleopReason::ReportsStale;
  } else if ((state_.buttons & config_.deadman) != config_.deadman) {
    out.reason = TeleopReason::DeadmanReleased;
  } else {
    out.reason = TeleopReason::Moving;
    out.command.v = config_.max_v * shapeAxis(state_.ly, config_.dead_zone);
    out.command.omega = -config_.max_omega * shapeAxis(state_.rx, config_.dead_zone);
  }
  return out;
}

}  // namespace linenav::usb
