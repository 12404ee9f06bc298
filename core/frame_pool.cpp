// SPDX-License-Identifier: MIT
// FramePool: see frame_pool.hpp for the invariants.
#include "linenav/core/frame_pool.hpp"

#include <bit>
#include <stdexcept>

namespace linenav::core {

FramePool::FramePool(std::size_t slots, ImageFormat format)
    : format_(format),
      storage_(nullptr),
      slots_(slots),
      lent_(new std::atomic<bool>[slots]),
      // The free ring must hold every slot at once, and SpscRing needs a power of two.
      free_(std::bit_ceil(std::max<std::size_t>(slots, 2))) {
  if (slots == 0 || slots > UINT32_MAX) {
    throw std::invalid_argument("FramePool needs between 1 and 2^32-1 slots");
  }
  if (format.width <= 0 || format.height <= 0 || (format.channels != 1 && format.channels != 3)) {
    throw std::invalid_argument("FramePool image format must be positive width/height and 1 or 3 channels");
  }
  storage_ = std::make_unique<std::uint8_t[]>(format.bytes() * slots);
  for (std::size_t i = 0; i < slots; ++i) {
    slots_[i].format = format;
    slots_[i].pixels = storage_.get() + i * format.bytes();
    lent_[i].store(false, std::memory_order_relaxed);
    if (!free_.tryPush(static_cast<std::uint32_t>(i))) {
      throw std::logic_error("FramePool free ring smaller than the slot count");
    }
  }
}

std::optional<FrameRef> FramePool::acquire() noexcept {
  std::optional<std::uint32_t> index = free_.tryPop();
  if (!index) {
    exhausted_.fetch_add(1, std::memory_order_relaxed);
    return std::nullopt;
  }
  // The flag is only a guard against double release; the ring already ordered the
  // releaser's writes before our pop.
  lent_[*index].store(true, std::memory_order_relaxed);
  return FrameRef{*index, &slots_[*index]};
}

bool FramePool::release(FrameRef ref) noexcept {
  if (ref.index >= slots_.size() || ref.slot != &slots_[ref.index] ||
      !lent_[ref.index].exchange(false, std::memory_order_acq_rel)) {
    bad_releases_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  // Cannot fail: the ring holds every slot and this one was not in it.
  const bool pushed = free_.tryPush(ref.index);
  return pushed;
}

}  // namespace linenav::core
