// SPDX-License-Identifier: MIT
// A fixed set of N payload slots handed from one pipeline stage (the producer) to the next
// (the consumer) without copying a payload: the producer claims a free slot, fills it and
// publishes it with its metadata; the consumer takes the freshest published slot, the stale
// ones going straight back to the free ring, and gives its slot back when done with it.
// The extract stage hands feature sets to the match stage this way (repeat_pipeline.hpp).
//
// Invariants:
// - Every slot is always in exactly one place: the free ring, the ready ring, the
//   producer's hands (claimed, not yet published) or the consumer's (taken, not yet given
//   back). So no slot is ever lent twice, and a payload is never written while it is read.
// - Both rings have room for all N slots, so publishing and giving back never fail.
// - Two SPSC rings with fixed roles: the producer pushes `ready` and pops `free`; the
//   consumer pops `ready` and pushes `free` (skipped slots included). No other thread
//   touches either; the counters may be read from anywhere.
// - A claim that finds no free slot (the consumer holds or skips behind them all) gets
//   nothing and is counted (starved()); the producer drops its input.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>

#include "linenav/core/spsc_ring.hpp"

namespace linenav::pipeline {

template <class Payload, class Meta, std::size_t N>
class SlotHandoff {
  static_assert(N >= 1 && (N & (N - 1)) == 0, "the rings' capacity is the slot count: a power of two");

 public:
  struct Taken {
    std::uint32_t slot = 0;
    Meta meta{};
    std::size_t skipped = 0;  // published slots passed over for this one (given back)
  };

  // Before either stage's thread starts.
  SlotHandoff() : ready_(N), free_(N) {
    for (std::uint32_t i = 0; i < N; ++i) {
      if (!free_.tryPush(i)) throw std::logic_error("SlotHandoff: free ring too small");
    }
  }
  SlotHandoff(const SlotHandoff&) = delete;
  SlotHandoff& operator=(const SlotHandoff&) = delete;

  // Producer: a free slot to fill, or nothing (counted) when the consumer has them all.
  [[nodiscard]] std::optional<std::uint32_t> claim() noexcept {
    std::optional<std::uint32_t> slot = free_.tryPop();
    // Relaxed: a statistic, read by status only.
    if (!slot) starved_.fetch_add(1, std::memory_order_relaxed);
    return slot;
  }
  // Producer: hands a claimed, filled slot to the consumer. The ready ring's release
  // publishes the payload written before it.
  void publish(std::uint32_t slot, const Meta& meta) noexcept {
    // Cannot fail: N slots at most are in the ready ring, which holds N.
    (void)ready_.tryPush(Item{slot, meta});
  }

  // Consumer: the freshest published slot, or nothing. Skipped slots are given back.
  // The skipped slots go back only after popLatest has advanced the ready ring's head: given
  // back from inside it, the producer could claim one, refill it and find the ready ring
  // still full of the items being popped, and that publish would be lost with its slot.
  [[nodiscard]] std::optional<Taken> takeLatest() noexcept {
    std::array<std::uint32_t, N> stale{};
    std::size_t stale_count = 0;
    auto latest = ready_.popLatest([&](Item&& item) noexcept { stale[stale_count++] = item.slot; });
    for (std::size_t i = 0; i < stale_count; ++i) giveBack(stale[i]);
    if (!latest.item) return std::nullopt;
    return Taken{latest.item->slot, latest.item->meta, latest.skipped};
  }
  // Consumer: the taken slot is free again.
  void giveBack(std::uint32_t slot) noexcept {
    // Cannot fail: N slots at most are in the free ring, which holds N.
    (void)free_.tryPush(slot);
  }

  // The slot's payload, for whoever holds the slot.
  [[nodiscard]] Payload& payload(std::uint32_t slot) noexcept { return payloads_[slot]; }
  [[nodiscard]] const Payload& payload(std::uint32_t slot) const noexcept { return payloads_[slot]; }

  [[nodiscard]] static constexpr std::size_t slots() noexcept { return N; }
  // Published slots the consumer passed over for a fresher one.
  [[nodiscard]] std::uint64_t skipped() const noexcept { return ready_.skipped(); }
  // Claims that found no free slot.
  [[nodiscard]] std::uint64_t starved() const noexcept { return starved_.load(std::memory_order_relaxed); }
  // Slots in the ready and free rings now (a snapshot; the rest are in the stages' hands).
  [[nodiscard]] std::size_t readyNow() const noexcept { return ready_.size(); }
  [[nodiscard]] std::size_t freeNow() const noexcept { return free_.size(); }

 private:
  struct Item {
    std::uint32_t slot = 0;
    Meta meta{};
  };

  std::array<Payload, N> payloads_{};
  core::SpscRing<Item> ready_;
  core::SpscRing<std::uint32_t> free_;
  std::atomic<std::uint64_t> starved_{0};
};

}  // namespace linenav::pipeline
