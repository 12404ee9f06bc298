// SPDX-License-Identifier: MIT
// Preallocated image slots shared by the acquisition stage and the stage that finishes
// with a frame, so the steady state copies and allocates no image buffers.
//
// Invariants:
// - All slot memory is allocated in the constructor and never resized.
// - A slot is in exactly one of two states: free (its index sits in the free ring) or
//   lent (a FrameRef for it exists). acquire() moves free -> lent, release() lent -> free;
//   an atomic flag per slot refuses a second release of the same lend.
// - acquire() is called by one thread (the producer, usually the camera stage) and
//   release() by one thread (the stage that drops the frame); the free list is an
//   SpscRing from the releasing thread back to the acquiring one.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "linenav/core/clock.hpp"
#include "linenav/core/spsc_ring.hpp"

namespace linenav::core {

// Layout of the pixels in a slot; matches what OpenCV can wrap without a copy.
struct ImageFormat {
  int width = 0;
  int height = 0;
  int channels = 1;  // 1: 8-bit gray, 3: 8-bit BGR
  [[nodiscard]] std::size_t stride() const noexcept { return static_cast<std::size_t>(width) * channels; }
  [[nodiscard]] std::size_t bytes() const noexcept { return stride() * static_cast<std::size_t>(height); }
};

struct FrameSlot {
  ImageFormat format;
  std::uint8_t* pixels = nullptr;  // format.bytes() bytes, owned by the pool
  std::uint64_t sequence = 0;      // set by the producer for each lend
  Timestamp capture_time{};        // set by the producer for each lend
};

// A lent slot. Trivially copyable so it can travel through rings; only the pool's single
// releasing thread may hand it back.
struct FrameRef {
  std::uint32_t index = 0;
  FrameSlot* slot = nullptr;
  [[nodiscard]] explicit operator bool() const noexcept { return slot != nullptr; }
  FrameSlot* operator->() const noexcept { return slot; }
};

class FramePool {
 public:
  FramePool(std::size_t slots, ImageFormat format);
  FramePool(const FramePool&) = delete;
  FramePool& operator=(const FramePool&) = delete;

  // Producer side: a free slot, or nothing when all are lent (the caller drops the frame).
  [[nodiscard]] std::optional<FrameRef> acquire() noexcept;

  // Releasing side: returns the slot. False when the ref is not one of ours or was
  // already released (a bug in the caller; counted, never a double hand-out).
  [[nodiscard]] bool release(FrameRef ref) noexcept;

  [[nodiscard]] std::size_t slots() const noexcept { return slots_.size(); }
  [[nodiscard]] const ImageFormat& format() const noexcept { return format_; }
  [[nodiscard]] std::size_t available() const noexcept { return free_.size(); }
  [[nodiscard]] std::uint64_t exhausted() const noexcept { return exhausted_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t badReleases() const noexcept { return bad_releases_.load(std::memory_order_relaxed); }

 private:
  ImageFormat format_;
  std::unique_ptr<std::uint8_t[]> storage_;
  std::vector<FrameSlot> slots_;
  std::unique_ptr<std::atomic<bool>[]> lent_;
  SpscRing<std::uint32_t> free_;
  std::atomic<std::uint64_t> exhausted_{0};
  std::atomic<std::uint64_t> bad_releases_{0};
};

}  // namespace linenav::core
