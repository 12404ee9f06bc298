// SPDX-License-Identifier: MIT
// Monotonic time for the whole pipeline: nanosecond timestamps from the steady clock,
// absolute-deadline periodic sleeps that do not drift, and deadline arithmetic.
//
// std::chrono::steady_clock is CLOCK_MONOTONIC on Linux (libstdc++), so timestamps taken
// here and deadlines slept on with clock_nanosleep(CLOCK_MONOTONIC) share one time base.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace linenav::core {

using Clock = std::chrono::steady_clock;
using Timestamp = Clock::time_point;
using Duration = std::chrono::nanoseconds;

[[nodiscard]] inline Timestamp now() noexcept { return Clock::now(); }

[[nodiscard]] inline std::int64_t toNs(Timestamp t) noexcept {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}
[[nodiscard]] inline Timestamp fromNs(std::int64_t ns) noexcept {
  return Timestamp(std::chrono::duration_cast<Clock::duration>(std::chrono::nanoseconds(ns)));
}
[[nodiscard]] inline double toSeconds(Duration d) noexcept { return std::chrono::duration<double>(d).count(); }
[[nodiscard]] inline Duration fromSeconds(double s) noexcept {
  return std::chrono::duration_cast<Duration>(std::chrono::duration<double>(s));
}

// Sleeps until an absolute steady-clock time (clock_nanosleep with TIMER_ABSTIME);
// restarts after signals. Returns at once for a time in the past.
void sleepUntil(Timestamp deadline) noexcept;

// The wall-clock time now in UTC as ISO 8601 to the second (2026-12-13T16:44:21Z), for
// records a person reads (recording dates, the e-stop latch).
[[nodiscard]] std::string utcIsoNow();

// A deadline relative to an origin (a frame's capture time): the paper's 6 Hz loop
// gives origin + 1/6 s.
struct Deadline {
  Timestamp origin{};
  Duration budget{};

  [[nodiscard]] Timestamp at() const noexcept { return origin + budget; }
  [[nodiscard]] bool missed(Timestamp t) const noexcept { return t > at(); }
  [[nodiscard]] Duration remaining(Timestamp t) const noexcept { return at() - t; }
};

// Wakes at start + k * period for k = 1, 2, ... Late wake-ups do not shift later ones;
// when a wake-up is more than one period late, the missed ticks are skipped and counted
// rather than fired in a burst.
class PeriodicTimer {
 public:
  PeriodicTimer(Duration period, Timestamp start = now()) noexcept;

  // Sleeps to the next tick and returns its time.
  Timestamp wait() noexcept;

  [[nodiscard]] Duration period() const noexcept { return period_; }
  [[nodiscard]] std::uint64_t overruns() const noexcept { return overruns_; }
  [[nodiscard]] Timestamp nextTick() const noexcept { return next_; }

 private:
  Duration period_;
  Timestamp next_;
  std::uint64_t overruns_ = 0;
};

}  // namespace linenav::core
