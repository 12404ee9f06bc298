// SPDX-License-Identifier: MIT
// A fixed-size latency histogram that one thread records into and any thread reads:
// log-spaced buckets from 1 us to ~100 s (24 per decade, so a percentile is within ~5% of
// the true value), plus exact last/max/count. No allocation, no locks; recording is a few
// relaxed atomic adds, cheap enough for a stage's per-frame path.
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>

namespace linenav::core {

class LatencyHistogram {
 public:
  static constexpr int kPerDecade = 24;
  static constexpr int kDecades = 8;  // 1e-6 .. 1e2 s
  static constexpr int kBuckets = kPerDecade * kDecades + 2;  // + underflow and overflow

  // Single writer.
  void record(double seconds) noexcept {
    const int b = bucketOf(seconds);
    buckets_[static_cast<std::size_t>(b)].fetch_add(1, std::memory_order_relaxed);
    count_.fetch_add(1, std::memory_order_relaxed);
    last_ns_.store(toNs(seconds), std::memory_order_relaxed);
    if (toNs(seconds) > max_ns_.load(std::memory_order_relaxed)) {
      max_ns_.store(toNs(seconds), std::memory_order_relaxed);
    }
  }

  [[nodiscard]] std::uint64_t count() const noexcept { return count_.load(std::memory_order_relaxed); }
  [[nodiscard]] double last() const noexcept { return static_cast<double>(last_ns_.load(std::memory_order_relaxed)) * 1e-9; }
  [[nodiscard]] double max() const noexcept { return static_cast<double>(max_ns_.load(std::memory_order_relaxed)) * 1e-9; }

  // The q-quantile (0..1), as the upper edge of the bucket that holds it (an upper bound
  // within one bucket width); 0 when nothing was recorded.
  [[nodiscard]] double quantile(double q) const noexcept {
    std::array<std::uint64_t, kBuckets> snap{};
    std::uint64_t total = 0;
    for (int i = 0; i < kBuckets; ++i) {
      snap[static_cast<std::size_t>(i)] = buckets_[static_cast<std::size_t>(i)].load(std::memory_order_relaxed);
      total += snap[static_cast<std::size_t>(i)];
    }
    if (total == 0) return 0.0;
    const auto rank = static_cast<std::uint64_t>(std::ceil(std::clamp(q, 0.0, 1.0) * static_cast<double>(total)));
    std::uint64_t seen = 0;
    for (int i = 0; i < kBuckets; ++i) {
      seen += snap[static_cast<std::size_t>(i)];
      if (seen >= std::max<std::uint64_t>(rank, 1)) return std::min(upperEdge(i), max());
    }
    return max();
  }

  // Bucket i's count (0 .. kBuckets-1; 0 is the underflow, the last the overflow) and its
  // upper edge in seconds, e.g. to draw the histogram.
  [[nodiscard]] std::uint64_t bucketCount(int i) const noexcept {
    return buckets_[static_cast<std::size_t>(i)].load(std::memory_order_relaxed);
  }
  [[nodiscard]] static double bucketUpperEdge(int i) noexcept { return upperEdge(i); }

  void reset() noexcept {
    for (auto& b : buckets_) b.store(0, std::memory_order_relaxed);
    count_.store(0, std::memory_order_relaxed);
    last_ns_.store(0, std::memory_order_relaxed);
    max_ns_.store(0, std::memory_order_relaxed);
  }

 private:
  static std::int64_t toNs(double s) noexcept { return static_cast<std::int64_t>(s * 1e9); }
  static int bucketOf(double s) noexcept {
    if (!(s >= 1e-6)) return 0;  // also catches NaN
    const int b = 1 + static_cast<int>(std::floor((std::log10(s) + 6.0) * kPerDecade));
    return std::min(b, kBuckets - 1);
  }
  static double upperEdge(int bucket) noexcept {
    if (bucket == 0) return 1e-6;
    return std::pow(10.0, static_cast<double>(bucket) / kPerDecade - 6.0);
  }

  std::array<std::atomic<std::uint64_t>, kBuckets> buckets_{};
  std::atomic<std::uint64_t> count_{0};
  std::atomic<std::int64_t> last_ns_{0};
  std::atomic<std::int64_t> max_ns_{0};
};

}  // namespace linenav::core
