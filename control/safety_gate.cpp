// SPDX-License-Identifier: MIT
// See safety_gate.hpp.
#include "linenav/control/safety_gate.hpp"

#include <cmath>

#include "linenav/core/enum_names.hpp"

namespace linenav::control {

namespace {
constexpr core::EnumNames<StopReason, 7> kStopReasonNames{
    {"none", "operator_request", "watchdog", "end_of_map", "localization_lost", "control_degenerate", "robot_fault"}};
static_assert(kStopReasonNames.size() == static_cast<std::size_t>(StopReason::robot_fault) + 1);
}  // namespace

const char* toString(StopReason r) noexcept {
  return kStopReasonNames.name(r);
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
