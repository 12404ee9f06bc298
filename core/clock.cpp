// SPDX-License-Identifier: MIT
// Absolute sleeps on CLOCK_MONOTONIC; see clock.hpp.
#include "linenav/core/clock.hpp"

#include <cerrno>
#include <ctime>

namespace linenav::core {

void sleepUntil(Timestamp deadline) noexcept {
  const std::int64_t ns = toNs(deadline);
  if (ns <= 0) {
    return;
  }
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

PeriodicTimer::PeriodicTimer(Duration period, Timestamp start) noexcept : period_(period), next_(start + period) {}

Timestamp PeriodicTimer::wait() noexcept {
  sleepUntil(next_);
  const Timestamp tick = next_;
  next_ += period_;
  const Timestamp t = now();
  if (t >= next_) {
    // We woke more than a period late: skip to the first tick still ahead.
    const auto behind = (t - next_) / period_ + 1;
    overruns_ += static_cast<std::uint64_t>(behind);
    next_ += period_ * behind;
  }
  return tick;
}

std::string utcIsoNow() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace linenav::core
