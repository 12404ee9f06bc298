// SPDX-License-Identifier: MIT
// FramePool across two threads, as in the pipeline: the acquiring thread lends slots
// through a ring, the other thread checks ownership and releases them. A slot lent twice
// at once shows up as two owners writing the same buffer.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "linenav/core/frame_pool.hpp"

namespace linenav::core {
namespace {

TEST(FramePoolStress, NoSlotIsEverLentTwiceAtOnce) {
  constexpr std::uint64_t kFrames = 200'000;
  FramePool pool(4, ImageFormat{16, 16, 1});
  SpscRing<FrameRef> handoff(8);
  std::atomic<bool> done{false};
  std::uint64_t mismatches = 0;
  std::uint64_t received = 0;

  std::thread producer([&] {
    for (std::uint64_t seq = 1; seq <= kFrames;) {
      auto ref = pool.acquire();
      if (!ref) continue;  // all lent: the consumer is behind; try again
      (*ref)->sequence = seq;
      // Stamp the buffer with the sequence; the consumer checks it is intact.
      for (std::size_t k = 0; k < 8; ++k) (*ref)->pixels[k] = static_cast<std::uint8_t>(seq >> (8 * k));
      while (!handoff.tryPush(*ref)) {
      }
      ++seq;
    }
    done.store(true, std::memory_order_release);
  });
  while (!done.load(std::memory_order_acquire) || !handoff.empty()) {
    auto ref = handoff.tryPop();
    if (!ref) continue;
    std::uint64_t stamped = 0;
    for (std::size_t k = 0; k < 8; ++k) stamped |= static_cast<std::uint64_t>((*ref)->pixels[k]) << (8 * k);
    if (stamped != (*ref)->sequence) ++mismatches;
    ++received;
    ASSERT_TRUE(pool.release(*ref));
  }
  producer.join();
  EXPECT_EQ(received, kFrames);
  EXPECT_EQ(mismatches, 0u);
  EXPECT_EQ(pool.badReleases(), 0u);
  EXPECT_EQ(pool.available(), 4u);
}

}  // namespace
}  // namespace linenav::core
