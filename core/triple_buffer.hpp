// SPDX-License-Identifier: MIT
// A wait-free triple buffer: one writer hands the newest of a stream of large values (an
// image and its overlay) to one reader, and neither ever waits for the other.
//
// Three buffers: the writer fills its own (back()), then publish() swaps it with the middle
// one and marks the middle fresh; the reader's take() swaps its own with the middle one when
// that is fresh. Each side only ever touches the buffer it owns, so a reader can never see a
// frame half written (no torn read, no retry), and a writer that publishes faster than the
// reader takes simply replaces the unread middle buffer (the older frame is dropped; published()
// minus taken() counts them). The swap is one atomic exchange (acq_rel): the writes into a
// buffer happen before the exchange that publishes it, and the reader's exchange that takes it
// happens before its reads. Unlike core::Seqlock the value need not be trivially copyable:
// buffers are filled in place and keep their capacity, so a steady stream allocates nothing.
//
// The writer may change from one thread to another (a pipeline stopped and another started)
// when the hand-over is ordered (a join); the same holds for the reader.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

namespace linenav::core {

template <typename T>
class TripleBuffer {
 public:
  TripleBuffer() = default;
  // Each of the three buffers is made by make() (e.g. with preallocated space: a copy would
  // not keep a vector's capacity, and would share a cv::Mat's pixels).
  template <typename Make>
  explicit TripleBuffer(Make make) : buffers_{make(), make(), make()} {}

  // Writer: the buffer to fill; it stays the writer's until publish().
  [[nodiscard]] T& back() noexcept { return buffers_[back_]; }
  // Writer: makes back() the newest value and gives the writer another buffer to fill.
  void publish() noexcept {
    const std::uint8_t old = middle_.exchange(static_cast<std::uint8_t>(back_ | kFresh), std::memory_order_acq_rel);
    back_ = static_cast<std::uint8_t>(old & kIndex);
    published_.fetch_add(1, std::memory_order_relaxed);
  }

  // Reader: the newest value published since the last take, or nullptr when none came. The
  // value stays the reader's (unchanged) until its next take().
  [[nodiscard]] const T* take() noexcept {
    if ((middle_.load(std::memory_order_relaxed) & kFresh) == 0) return nullptr;
    const std::uint8_t old = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = static_cast<std::uint8_t>(old & kIndex);
    taken_.fetch_add(1, std::memory_order_relaxed);
    return &buffers_[front_];
  }
  // Reader: the value of the last successful take() (a default one before any).
  [[nodiscard]] const T& front() const noexcept { return buffers_[front_]; }

  [[nodiscard]] std::uint64_t published() const noexcept { return published_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t taken() const noexcept { return taken_.load(std::memory_order_relaxed); }

 private:
  static constexpr std::uint8_t kIndex = 0x3;
  static constexpr std::uint8_t kFresh = 0x4;

  std::array<T, 3> buffers_{};
  std::uint8_t back_ = 0;  // the writer's
  alignas(64) std::atomic<std::uint8_t> middle_{1};
  alignas(64) std::uint8_t front_ = 2;  // the reader's
  std::atomic<std::uint64_t> published_{0};
  std::atomic<std::uint64_t> taken_{0};
};

}  // namespace linenav::core
