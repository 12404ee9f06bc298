// SPDX-License-Identifier: MIT
// Single-threaded semantics of SpscRing: full, empty, wrap-around, skip-to-latest, counters.
#include "linenav/core/spsc_ring.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

namespace linenav::core {
namespace {

TEST(SpscRing, RejectsCapacityThatIsNotAPowerOfTwo) {
  EXPECT_THROW(SpscRing<int>(3), std::invalid_argument);
  EXPECT_THROW(SpscRing<int>(0), std::invalid_argument);
  EXPECT_THROW(SpscRing<int>(1), std::invalid_argument);
  EXPECT_NO_THROW(SpscRing<int>(2));
}

TEST(SpscRing, PopOnEmptyReturnsNothing) {
  SpscRing<int> ring(4);
  EXPECT_TRUE(ring.empty());
  EXPECT_FALSE(ring.tryPop().has_value());
  auto latest = ring.popLatest();
  EXPECT_FALSE(latest.item.has_value());
  EXPECT_EQ(latest.skipped, 0u);
}

TEST(SpscRing, RingDropsNewestWhenFull) {
  SpscRing<int> ring(4);
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(ring.tryPush(i));
  EXPECT_EQ(ring.size(), 4u);
  EXPECT_FALSE(ring.tryPush(99));
  EXPECT_FALSE(ring.tryPush(100));
  EXPECT_EQ(ring.dropped(), 2u);
  // The four accepted items come out in order; the refused ones never appear.
  for (int i = 0; i < 4; ++i) {
    auto v = ring.tryPop();
    ASSERT_TRUE(v);
    EXPECT_EQ(*v, i);
  }
  EXPECT_FALSE(ring.tryPop());
}

TEST(SpscRing, WrapsAroundKeepingFifoOrder) {
  SpscRing<int> ring(4);
  int next_in = 0;
  int next_out = 0;
  // 1000 rounds of push 3 / pop 3 cross the buffer end many times at every offset.
  for (int round = 0; round < 1000; ++round) {
    for (int k = 0; k < 3; ++k) ASSERT_TRUE(ring.tryPush(next_in++));
    for (int k = 0; k < 3; ++k) {
      auto v = ring.tryPop();
      ASSERT_TRUE(v);
      ASSERT_EQ(*v, next_out++);
    }
  }
  EXPECT_EQ(ring.dropped(), 0u);
  EXPECT_TRUE(ring.empty());
}

TEST(SpscRing, PopLatestSkipsToFreshestAndCounts) {
  SpscRing<int> ring(8);
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(ring.tryPush(i));
  auto latest = ring.popLatest();
  ASSERT_TRUE(latest.item);
  EXPECT_EQ(*latest.item, 4);
  EXPECT_EQ(latest.skipped, 4u);
  EXPECT_EQ(ring.skipped(), 4u);
  EXPECT_TRUE(ring.empty());
  ASSERT_TRUE(ring.tryPush(7));
  latest = ring.popLatest();
  ASSERT_TRUE(latest.item);
  EXPECT_EQ(*latest.item, 7);
  EXPECT_EQ(latest.skipped, 0u);
  EXPECT_EQ(ring.skipped(), 4u);
}

TEST(SpscRing, PopLatestAfterWrapAround) {
  SpscRing<int> ring(4);
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(ring.tryPush(i));
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(ring.tryPop());
  for (int i = 10; i < 14; ++i) ASSERT_TRUE(ring.tryPush(i));  // indices 3..6: wraps
  auto latest = ring.popLatest();
  ASSERT_TRUE(latest.item);
  EXPECT_EQ(*latest.item, 13);
  EXPECT_EQ(latest.skipped, 3u);
}

TEST(SpscRing, PopLatestHandsSkippedItemsBackOldestFirst) {
  SpscRing<int> ring(8);
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(ring.tryPush(i * 10));
  std::vector<int> skipped;
  auto latest = ring.popLatest([&skipped](int&& v) noexcept { skipped.push_back(v); });
  ASSERT_TRUE(latest.item);
  EXPECT_EQ(*latest.item, 30);
  EXPECT_EQ(skipped, (std::vector<int>{0, 10, 20}));
  EXPECT_EQ(ring.skipped(), 3u);
}

TEST(SpscRing, SkippedAndRemainingItemsAreDestroyed) {
  auto tracker = std::make_shared<int>(0);
  {
    SpscRing<std::shared_ptr<int>> ring(8);
    for (int i = 0; i < 6; ++i) ASSERT_TRUE(ring.tryPush(tracker));
    EXPECT_EQ(tracker.use_count(), 7);
    {
      auto latest = ring.popLatest();
      EXPECT_EQ(latest.skipped, 5u);
      EXPECT_EQ(tracker.use_count(), 2);  // ours + the one in `latest`
    }
    EXPECT_EQ(tracker.use_count(), 1);
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(ring.tryPush(tracker));
    EXPECT_EQ(tracker.use_count(), 4);
  }
  // The ring's destructor released what was still queued.
  EXPECT_EQ(tracker.use_count(), 1);
}

TEST(SpscRing, MoveOnlyItems) {
  SpscRing<std::unique_ptr<std::string>> ring(2);
  ASSERT_TRUE(ring.tryPush(std::make_unique<std::string>("a")));
  ASSERT_TRUE(ring.tryEmplace(std::make_unique<std::string>("b")));
  EXPECT_FALSE(ring.tryPush(std::make_unique<std::string>("c")));
  auto a = ring.tryPop();
  ASSERT_TRUE(a);
  EXPECT_EQ(**a, "a");
}

}  // namespace
}  // namespace linenav::core
