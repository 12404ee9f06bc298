// SPDX-License-Identifier: MIT
// The last check before a command leaves the control stage: a command computed after its
// deadline (capture time of its frame + budget) is refused, and so is every command while a
// stop is latched or a command that is not finite. A refused command becomes (0, 0); every
// refusal is counted by cause.
//
// Threads: admit() is called by the control stage; latchStop(), release() and the
// accessors may be called from any thread (the watchdog latches, the operator releases).
// The state is atomics only. A latched stop keeps its first reason until release().
#pragma once

#include <atomic>
#include <cstdint>

#include "linenav/core/clock.hpp"
#include "linenav/core/types.hpp"

namespace linenav::control {

enum class StopReason : std::uint8_t {
  none,
  operator_request,  // e-stop button, linenavctl
  watchdog,          // a stage stalled or deadline misses persisted
  end_of_map,
  localization_lost,
  control_degenerate,  // IbvsLaw could not produce a command
  robot_fault,
};

[[nodiscard]] const char* toString(StopReason r) noexcept;

enum class GateVerdict : std::uint8_t { passed, refused_late, refused_latched, refused_invalid };

struct GateOutput {
  core::VelocityCommand command;  // the input when passed, else (0, 0)
  GateVerdict verdict = GateVerdict::refused_invalid;
  [[nodiscard]] bool passed() const noexcept { return verdict == GateVerdict::passed; }
};

struct GateCounters {
  std::uint64_t passed = 0;
  std::uint64_t refused_late = 0;
  std::uint64_t refused_latched = 0;
  std::uint64_t refused_invalid = 0;
  [[nodiscard]] std::uint64_t refused() const noexcept { return refused_late + refused_latched + refused_invalid; }
};

class SafetyGate {
 public:
  // `now` is when the command is about to be sent. A latched stop wins over lateness.
  [[nodiscard]] GateOutput admit(core::VelocityCommand command, const core::Deadline& deadline,
                                 core::Timestamp now) noexcept;

  // reason must not be `none`; a `none` is recorded as operator_request.
  void latchStop(StopReason reason) noexcept;
  void release() noexcept;

  [[nodiscard]] bool latched() const noexcept { return reason_.load(std::memory_order_acquire) != StopReason::none; }
  [[nodiscard]] StopReason reason() const noexcept { return reason_.load(std::memory_order_acquire); }
  [[nodiscard]] GateCounters counters() const noexcept;

 private:
  std::atomic<StopReason> reason_{StopReason::none};
  // Counters are statistics: relaxed is enough, nothing is ordered by them.
  std::atomic<std::uint64_t> passed_{0};
  std::atomic<std::uint64_t> refused_late_{0};
  std::atomic<std::uint64_t> refused_latched_{0};
  std::atomic<std::uint64_t> refused_invalid_{0};
};

}  // namespace linenav::control
