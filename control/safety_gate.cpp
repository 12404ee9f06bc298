// See safety_gate.hpp.
#include "linenav/control/safety_gate.hpp"

#include <cmath>

namespace linenav::control {

const char* toString(StopReason r) noexcept {
  switch (r) {
    case StopReason::none:
      return "none";
    case StopReason::operator_request:
      return "operator_request";
    case StopReason::watchdog:
      return "watchdog";
    case StopReason::end_of_map:
      return "end_of_map";
    case StopReason::localization_lost:
      return "localization_lost";
    case StopReason::control_degenerate:
      return "control_degenerate";
    case StopReason::robot_fault:
      return "robot_fault";
  }
  return "unknown";
}

GateOutput SafetyGate::admit(core::VelocityCommand command, const core::Deadline& deadline,
                             core::Timestamp now) noexcept {
  GateOutput out;
  if (latched()) {
    out.verdict = GateVerdict::refused_latched;
    refused_latched_.fetch_add(1, std::memory_order_relaxed);
  } else if (!std::isfinite(command.v) || !std::isfinite(command.omega)) {
    out.verdict = GateVerdict::refused_invalid;
    refused_invalid_.fetch_add(1, std::memory_order_relaxed);
  } else if (deadline.missed(now)) {
    out.verdict = GateVerdict::refused_late;
    refused_late_.fetch_add(1, std::memory_order_relaxed);
  } else {
    out.verdict = GateVerdict::passed;
    out.command = command;
    passed_.fetch_add(1, std::memory_order_relaxed);
  }
  return out;
}

void SafetyGate::latchStop(StopReason reason) noexcept {
  if (reason == StopReason::none) reason = StopReason::operator_request;
  StopReason expected = StopReason::none;
  // Only the first cause is kept: it is the one a person needs to see.
  reason_.compare_exchange_strong(expected, reason, std::memory_order_acq_rel, std::memory_order_acquire);
}

void SafetyGate::release() noexcept {
  reason_.store(StopReason::none, std::memory_order_release);
}

GateCounters SafetyGate::counters() const noexcept {
  GateCounters c;
  c.passed = passed_.load(std::memory_order_relaxed);
  c.refused_late = refused_late_.load(std::memory_order_relaxed);
  c.refused_latched = refused_latched_.load(std::memory_order_relaxed);
  c.refused_invalid = refused_invalid_.load(std::memory_order_relaxed);
  return c;
}

}  // namespace linenav::control
