// A single-writer seqlock: one thread publishes a trivially copyable snapshot, any number of
// readers copy it without ever blocking the writer. Used for state that is read whole and
// often by slower threads (the status server reading the pipeline's counters, the control
// stage reading the robot driver's latest state).
//
// Invariants:
// - Only one thread calls store(); load() may be called from any thread.
// - The sequence is odd while a store is in progress; a reader retries when it saw an odd
//   sequence or the sequence changed during its copy, so it never returns a torn value.
// - The payload is copied through relaxed atomic byte-wise accesses bracketed by fences
//   (the standard seqlock pattern expressed without data races on the payload).
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace linenav::core {

template <typename T>
class Seqlock {
  static_assert(std::is_trivially_copyable_v<T>, "a seqlock snapshot must be trivially copyable");

 public:
  Seqlock() noexcept { store(T{}); }
  explicit Seqlock(const T& initial) noexcept { store(initial); }

  // Writer side only.
  void store(const T& value) noexcept {
    const std::uint64_t seq = seq_.load(std::memory_order_relaxed);
    seq_.store(seq + 1, std::memory_order_relaxed);
    // release fence: the odd sequence is visible before any payload byte changes.
    std::atomic_thread_fence(std::memory_order_release);
    copyIn(value);
    seq_.store(seq + 2, std::memory_order_release);
  }

  // Any thread. Spins only while a store is in progress (a few hundred nanoseconds).
  [[nodiscard]] T load() const noexcept {
    T out;
    for (;;) {
      const std::uint64_t before = seq_.load(std::memory_order_acquire);
      if ((before & 1U) != 0) continue;
      copyOut(out);
      // acquire fence: the payload reads happen before the second sequence read.
      std::atomic_thread_fence(std::memory_order_acquire);
      if (seq_.load(std::memory_order_relaxed) == before) return out;
    }
  }

  [[nodiscard]] std::uint64_t version() const noexcept { return seq_.load(std::memory_order_acquire) / 2; }

 private:
  void copyIn(const T& value) noexcept {
    const auto* src = reinterpret_cast<const unsigned char*>(&value);
    for (std::size_t i = 0; i < sizeof(T); ++i) data_[i].store(src[i], std::memory_order_relaxed);
  }
  void copyOut(T& out) const noexcept {
    auto* dst = reinterpret_cast<unsigned char*>(&out);
    for (std::size_t i = 0; i < sizeof(T); ++i) dst[i] = data_[i].load(std::memory_order_relaxed);
  }

  std::atomic<std::uint64_t> seq_{0};
  std::atomic<unsigned char> data_[sizeof(T)];
};

}  // namespace linenav::core
