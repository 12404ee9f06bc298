// SPDX-License-Identifier: MIT
// A single-writer seqlock for publishing a trivially copyable snapshot (robot state,
// ground truth) to any number of readers without a mutex.
//
// Invariants: one thread writes; readers retry while a write is in progress or when the
// sequence changed under them. The payload is copied word by word with atomic accesses,
// so a torn read is a detected retry, never a data race. No fences (TSan cannot model
// them): each payload store is a release, so a reader that sees any new word also sees
// the odd sequence written before it; each payload load is an acquire, so the sequence
// re-check cannot move ahead of the payload reads. On x86 both are plain moves.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace linenav::core {

template <typename T>
class Seqlock {
  static_assert(std::is_trivially_copyable_v<T>, "Seqlock copies the payload as raw words");
  static constexpr std::size_t kWords = (sizeof(T) + sizeof(std::uint64_t) - 1) / sizeof(std::uint64_t);

 public:
  Seqlock() noexcept { store(T{}); }
  explicit Seqlock(const T& initial) noexcept { store(initial); }

  // Writer only.
  void store(const T& value) noexcept {
    std::uint64_t words[kWords] = {};
    std::memcpy(words, &value, sizeof(T));
    const std::uint64_t s = seq_.load(std::memory_order_relaxed);
    seq_.store(s + 1, std::memory_order_relaxed);
    for (std::size_t i = 0; i < kWords; ++i) data_[i].store(words[i], std::memory_order_release);
    seq_.store(s + 2, std::memory_order_release);
  }

  [[nodiscard]] T load() const noexcept {
    std::uint64_t words[kWords];
    for (;;) {
      const std::uint64_t s1 = seq_.load(std::memory_order_acquire);
      if (s1 & 1) continue;
      for (std::size_t i = 0; i < kWords; ++i) words[i] = data_[i].load(std::memory_order_acquire);
      if (seq_.load(std::memory_order_relaxed) == s1) break;
    }
    T value;
    std::memcpy(&value, words, sizeof(T));
    return value;
  }

  // Number of completed writes.
  [[nodiscard]] std::uint64_t version() const noexcept { return seq_.load(std::memory_order_acquire) / 2; }

 private:
  alignas(64) std::atomic<std::uint64_t> seq_{0};
  std::atomic<std::uint64_t> data_[kWords];
};

}  // namespace linenav::core
