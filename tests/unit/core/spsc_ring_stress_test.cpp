// SPDX-License-Identifier: MIT
// Two-thread stress of SpscRing: 10^7 items through a small ring. The consumer checks
// strict order and an exact checksum, so any lost, duplicated or torn item fails.
// Labelled "concurrency" so `make sanitize` runs it under TSan.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <thread>

#include "linenav/core/spsc_ring.hpp"

namespace linenav::core {
namespace {

struct Item {
  std::uint64_t seq;
  std::uint64_t payload;  // derived from seq, so a torn read shows up
};

std::uint64_t mix(std::uint64_t x) {
  x ^= x >> 33;
  x *= 0xff51afd7ed558ccdULL;
  x ^= x >> 33;
  return x;
}

TEST(SpscRingStress, TenMillionItemsArriveInOrderWithExactChecksum) {
  constexpr std::uint64_t kItems = 10'000'000;
  SpscRing<Item> ring(1024);
  std::uint64_t expected_sum = 0;
  for (std::uint64_t i = 0; i < kItems; ++i) expected_sum += mix(i);

  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kItems;) {
      // A full ring is legal back-pressure here: retry the same item, count nothing lost.
      if (ring.tryPush(Item{i, mix(i)})) ++i;
    }
  });

  std::uint64_t next = 0;
  std::uint64_t sum = 0;
  std::uint64_t out_of_order = 0;
  std::uint64_t torn = 0;
  while (next < kItems) {
    if (auto item = ring.tryPop()) {
      if (item->seq != next) ++out_of_order;
      if (item->payload != mix(item->seq)) ++torn;
      sum += item->payload;
      ++next;
    }
  }
  producer.join();
  EXPECT_EQ(out_of_order, 0u);
  EXPECT_EQ(torn, 0u);
  EXPECT_EQ(sum, expected_sum);
  EXPECT_TRUE(ring.empty());
  // Every refusal was retried, so the drop count equals the refusals and nothing else.
  EXPECT_EQ(ring.skipped(), 0u);
}

TEST(SpscRingStress, PopLatestUnderLoadNeverGoesBackwards) {
  constexpr std::uint64_t kItems = 2'000'000;
  SpscRing<Item> ring(16);
  std::uint64_t accepted = 0;  // producer-only until the join
  std::atomic<bool> finished{false};
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kItems; ++i) {
      if (ring.tryPush(Item{i, mix(i)})) ++accepted;
    }
    finished.store(true, std::memory_order_release);
  });
  std::uint64_t last = 0;
  bool first = true;
  std::uint64_t backwards = 0;
  std::uint64_t torn = 0;
  std::uint64_t received = 0;
  std::uint64_t skipped = 0;
  auto take = [&](const SpscRing<Item>::Latest& got) {
    if (!got.item) return;
    if (!first && got.item->seq <= last) ++backwards;
    if (got.item->payload != mix(got.item->seq)) ++torn;
    last = got.item->seq;
    first = false;
    ++received;
    skipped += got.skipped;
  };
  while (!finished.load(std::memory_order_acquire)) take(ring.popLatest());
  producer.join();
  take(ring.popLatest());
  EXPECT_EQ(backwards, 0u);
  EXPECT_EQ(torn, 0u);
  EXPECT_TRUE(ring.empty());
  // Conservation: every accepted item was either delivered or skipped, and every item
  // was either accepted or counted as dropped.
  EXPECT_EQ(received + skipped, accepted);
  EXPECT_EQ(skipped, ring.skipped());
  EXPECT_EQ(accepted + ring.dropped(), kItems);
  EXPECT_GT(received, 0u);
}

}  // namespace
}  // namespace linenav::core
