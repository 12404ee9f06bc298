// SPDX-License-Identifier: MIT
// Bounded wait-free single-producer / single-consumer ring: the only way pipeline stages
// hand items to each other.
//
// Invariants:
// - Exactly one thread calls the producer side (tryPush, dropped) and exactly one thread
//   calls the consumer side (tryPop, popLatest, skipped). size(), empty() and the counters
//   may be read from any thread; they are snapshots.
// - Capacity is a power of two; head_ and tail_ increase monotonically (wrapping at 2^64,
//   which never happens in practice) and index the buffer masked by capacity - 1.
// - head_ is written only by the consumer, tail_ only by the producer. The producer keeps a
//   cached copy of head_ on its own cache line and reloads it only when the cached value
//   says the ring is full.
// - Each slot carries a sequence number next to its item: index + 1 once the item for that
//   index is constructed (published with release). tryPop polls the sequence of the slot it
//   is about to read instead of tail_, so a consumer waiting on an empty ring spins on a line
//   it must read anyway and never pulls the producer's index line away from it. This
//   matters when the consumer keeps up with the producer: with an index-polling consumer
//   every push paid for the index line and the slot line moving between the cores; now only
//   the slot line moves (tests/bench/ring, interleaved on 2 cores: 1.3x to 4.6x
//   boost::lockfree::spsc_queue's throughput, where the index-polling ring had 0.33x;
//   boost's own figure swings from run to run with whether its queue settles full or empty).
//   popLatest still reads tail_, which is published after the sequence, to learn how far
//   it may skip.
// - The slots are cache-line aligned with a line of padding either side, so no other heap
//   object shares a line with the first or last slot.
// - A push that finds the ring full never blocks: the new item is dropped and counted.
#pragma once

#include <atomic>
#include <cassert>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <optional>
#include <stdexcept>
#include <type_traits>
#include <utility>

namespace linenav::core {

// 64 bytes on every x86-64 and most ARM64 parts we run on; std::hardware_destructive_
// interference_size is not stable across GCC versions (it warns), so we fix it here.
inline constexpr std::size_t kCacheLine = 64;

template <typename T>
class SpscRing {
  static_assert(std::is_nothrow_destructible_v<T>, "items must be nothrow destructible");
  static_assert(std::is_nothrow_move_constructible_v<T>,
                "items must be nothrow move constructible: a pop must not throw halfway");

 public:
  // Result of popLatest: the freshest item, and how many older items were discarded.
  struct Latest {
    std::optional<T> item;
    std::size_t skipped = 0;
  };

  explicit SpscRing(std::size_t capacity) : capacity_(capacity), mask_(capacity - 1) {
    if (capacity < 2 || (capacity & (capacity - 1)) != 0) {
      throw std::invalid_argument("SpscRing capacity must be a power of two >= 2");
    }
    storage_ = static_cast<std::byte*>(::operator new(storageBytes(), std::align_val_t{kSlotAlign}));
    slots_ = reinterpret_cast<Slot*>(storage_ + kSlotAlign);
    for (std::size_t i = 0; i < capacity_; ++i) {
      // Slot i first holds index i: sequence i means "not yet written" (it waits for i + 1).
      ::new (static_cast<void*>(&slots_[i])) Slot;
      slots_[i].sequence.store(i, std::memory_order_relaxed);  // published by starting the threads
    }
  }

  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;

  ~SpscRing() {
    const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
    for (std::uint64_t i = head_.load(std::memory_order_relaxed); i != tail; ++i) {
      std::destroy_at(slot(i));
    }
    for (std::size_t i = 0; i < capacity_; ++i) std::destroy_at(&slots_[i]);
    ::operator delete(storage_, std::align_val_t{kSlotAlign});
  }

  // Producer side. Returns false (and counts a drop) when the ring is full.
  template <typename... Args>
  [[nodiscard]] bool tryEmplace(Args&&... args) noexcept(std::is_nothrow_constructible_v<T, Args...>) {
    const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
    if (tail - cached_head_ == capacity_) {
      // acquire: the consumer's destruction of the slot we are about to reuse happened
      // before it published the new head.
      const std::uint64_t head = head_.load(std::memory_order_acquire);
      if (tail - head == capacity_) {
        // The counter lives on its own line: a producer retrying on a full ring must not
        // keep dirtying the line the consumer reads tail_ from.
        dropped_.store(dropped_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
        return false;
      }
      cached_head_ = head;
    }
    ::new (static_cast<void*>(slot(tail))) T(std::forward<Args>(args)...);
    // release (both): the item's construction is visible before the consumer sees the slot
    // ready (tryPop) or the new tail (popLatest, size).
    slots_[tail & mask_].sequence.store(tail + 1, std::memory_order_release);
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  [[nodiscard]] bool tryPush(const T& item) noexcept(std::is_nothrow_copy_constructible_v<T>) {
    return tryEmplace(item);
  }
  [[nodiscard]] bool tryPush(T&& item) noexcept { return tryEmplace(std::move(item)); }

  // Consumer side: the oldest item, or nothing when empty.
  [[nodiscard]] std::optional<T> tryPop() noexcept {
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    // acquire: pairs with the producer's release of this sequence, so the item is complete.
    if (slots_[head & mask_].sequence.load(std::memory_order_acquire) != head + 1) {
      return std::nullopt;  // nothing written: an idle consumer leaves its line clean
    }
    T* item = slot(head);
    std::optional<T> out(std::move(*item));
    std::destroy_at(item);
    head_.store(head + 1, std::memory_order_release);
    return out;
  }

  // Consumer side: discard everything but the newest item and return it. A vision stage
  // calls this because a stale frame is worth nothing to a controller.
  [[nodiscard]] Latest popLatest() noexcept {
    return popLatest([](T&&) noexcept {});
  }

  // The same, handing each skipped item (oldest first) to on_skip before it is destroyed,
  // e.g. to return a skipped frame's slot to its pool.
  template <typename OnSkip>
  [[nodiscard]] Latest popLatest(OnSkip&& on_skip) noexcept {
    static_assert(std::is_nothrow_invocable_v<OnSkip, T&&>, "on_skip must be noexcept");
    Latest out;
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    // "Latest" means what the producer has published now; acquire: every item below tail
    // is complete.
    const std::uint64_t tail = tail_.load(std::memory_order_acquire);
    if (head == tail) {
      return out;
    }
    const std::uint64_t last = tail - 1;
    for (std::uint64_t i = head; i != last; ++i) {
      T* skipped = slot(i);
      on_skip(std::move(*skipped));
      std::destroy_at(skipped);
    }
    out.skipped = static_cast<std::size_t>(last - head);
    T* item = slot(last);
    out.item.emplace(std::move(*item));
    std::destroy_at(item);
    head_.store(tail, std::memory_order_release);
    if (out.skipped != 0) {
      skipped_.store(skipped_.load(std::memory_order_relaxed) + out.skipped, std::memory_order_relaxed);
    }
    return out;
  }

  // Any thread; approximate while both sides run.
  [[nodiscard]] std::size_t size() const noexcept {
    const std::uint64_t tail = tail_.load(std::memory_order_acquire);
    const std::uint64_t head = head_.load(std::memory_order_acquire);
    return static_cast<std::size_t>(tail - head);
  }
  [[nodiscard]] bool empty() const noexcept { return size() == 0; }
  [[nodiscard]] std::size_t capacity() const noexcept { return capacity_; }
  // Items refused because the ring was full (producer's count).
  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }
  // Items discarded by popLatest (consumer's count).
  [[nodiscard]] std::uint64_t skipped() const noexcept { return skipped_.load(std::memory_order_relaxed); }

 private:
  static_assert(kCacheLine % alignof(std::atomic<std::uint64_t>) == 0);

  struct Slot {
    std::atomic<std::uint64_t> sequence;  // index + 1 once the item for index is constructed
    alignas(T) std::byte bytes[sizeof(T)];
  };
  static constexpr std::size_t kSlotAlign = alignof(Slot) > kCacheLine ? alignof(Slot) : kCacheLine;

  T* slot(std::uint64_t index) noexcept {
    return std::launder(reinterpret_cast<T*>(&slots_[index & mask_].bytes));
  }
  // The slots plus one padding line before and after, rounded up to whole lines.
  [[nodiscard]] std::size_t storageBytes() const noexcept {
    return (capacity_ * sizeof(Slot) + 3 * kSlotAlign - 1) / kSlotAlign * kSlotAlign;
  }

  const std::size_t capacity_;
  const std::uint64_t mask_;
  Slot* slots_ = nullptr;
  std::byte* storage_ = nullptr;

  // Consumer-owned line.
  alignas(kCacheLine) std::atomic<std::uint64_t> head_{0};

  // Producer-owned line.
  alignas(kCacheLine) std::atomic<std::uint64_t> tail_{0};
  std::uint64_t cached_head_ = 0;

  // Counters are read by the status thread at any time; keeping them off the index lines
  // means neither a reader nor a counting side disturbs the hot path of the other.
  alignas(kCacheLine) std::atomic<std::uint64_t> dropped_{0};
  alignas(kCacheLine) std::atomic<std::uint64_t> skipped_{0};
  // Keeps whatever follows the ring in memory off the last counter's line.
  [[maybe_unused]] std::byte pad_[kCacheLine - sizeof(std::uint64_t)];
};

static_assert(std::atomic<std::uint64_t>::is_always_lock_free, "the ring needs lock-free 64-bit atomics");

}  // namespace linenav::core
