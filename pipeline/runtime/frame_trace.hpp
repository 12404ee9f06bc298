// SPDX-License-Identifier: MIT
// A per-frame trace of the threaded repeat pipeline, for diagnosing a run against the
// offline loop frame by frame (tests/integration/daemon_loop): what each stage did with
// each frame, keyed by the frame's capture time.
//
// Guarantees:
// - Three logs, each written by exactly one pipeline thread (acquire, match, control) into
//   storage reserved up front: appending never allocates, locks or blocks; when a log is
//   full further records are only counted.
// - Entries [0, size()) of a log are complete and may be read from any thread while the
//   pipeline runs (size() is published with release after the entry is written).
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <type_traits>
#include <vector>

#include "linenav/control/obstacle_governor.hpp"
#include "linenav/core/clock.hpp"
#include "linenav/core/types.hpp"
#include "linenav/pipeline/map/navigator.hpp"

namespace linenav::pipeline {

template <typename T>
class TraceLog {
  static_assert(std::is_trivially_copyable_v<T>, "trace records are copied into reserved storage");

 public:
  explicit TraceLog(std::size_t capacity) : records_(capacity) {}
  // Single writer.
  void append(const T& r) noexcept {
    const std::size_t n = size_.load(std::memory_order_relaxed);
    if (n == records_.size()) {
      overflow_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    records_[n] = r;
    size_.store(n + 1, std::memory_order_release);
  }
  [[nodiscard]] std::size_t size() const noexcept { return size_.load(std::memory_order_acquire); }
  [[nodiscard]] const T& operator[](std::size_t i) const noexcept { return records_[i]; }
  [[nodiscard]] std::uint64_t overflowed() const noexcept { return overflow_.load(std::memory_order_relaxed); }

 private:
  std::vector<T> records_;
  std::atomic<std::size_t> size_{0};
  std::atomic<std::uint64_t> overflow_{0};
};

// A frame the acquire stage delivered.
struct AcquireRecord {
  core::Timestamp capture{};
  core::Timestamp delivered{};  // grab() returned
  std::uint64_t sequence = 0;
  bool has_truth = false;
  core::Pose2 truth;  // the pose the camera saw from (simulated sources)
};

// A frame the match stage fed to the navigator.
struct NavRecord {
  core::Timestamp capture{};
  core::Timestamp extract_start{};
  core::Timestamp extracted{};
  core::Timestamp matched{};
  std::uint32_t skipped_before = 0;  // older feature sets skipped for this one
  NavDiagnostics diag;
  core::VelocityCommand command;
};

// What the control stage did with a command.
struct SendRecord {
  enum class Verdict : std::uint8_t { sent, late, latched };
  core::Timestamp capture{};
  core::Timestamp done{};  // handed to the robot driver, or refused
  Verdict verdict = Verdict::sent;
  core::VelocityCommand command;  // as handed to the driver (after the obstacle governor)
  bool governed = false;          // the obstacle governor ran (obstacle.enabled)
  control::ObstacleStatus obstacle;
};

struct FrameTrace {
  explicit FrameTrace(std::size_t capacity) : acquired(capacity), navigated(capacity), sent(capacity) {}
  TraceLog<AcquireRecord> acquired;
  TraceLog<NavRecord> navigated;
  TraceLog<SendRecord> sent;
};

}  // namespace linenav::pipeline
