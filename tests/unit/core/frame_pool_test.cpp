// SPDX-License-Identifier: MIT
// FramePool: every slot is lent at most once at a time, memory never moves, bad and
// double releases are refused and counted.
#include "linenav/core/frame_pool.hpp"

#include <gtest/gtest.h>

#include <set>
#include <vector>

namespace linenav::core {
namespace {

TEST(FramePool, LendsEverySlotOnceThenRefuses) {
  FramePool pool(5, ImageFormat{64, 48, 1});
  std::set<std::uint32_t> indices;
  std::set<const std::uint8_t*> buffers;
  std::vector<FrameRef> lent;
  for (int i = 0; i < 5; ++i) {
    auto ref = pool.acquire();
    ASSERT_TRUE(ref);
    EXPECT_TRUE(indices.insert(ref->index).second) << "slot " << ref->index << " handed out twice";
    EXPECT_TRUE(buffers.insert((*ref)->pixels).second);
    EXPECT_EQ((*ref)->format.bytes(), 64u * 48u);
    lent.push_back(*ref);
  }
  EXPECT_FALSE(pool.acquire());
  EXPECT_EQ(pool.exhausted(), 1u);
  EXPECT_EQ(pool.available(), 0u);
  for (const auto& ref : lent) EXPECT_TRUE(pool.release(ref));
  EXPECT_EQ(pool.available(), 5u);
}

TEST(FramePool, DoubleReleaseIsRefusedAndNeverDuplicatesASlot) {
  FramePool pool(2, ImageFormat{8, 8, 3});
  auto a = pool.acquire();
  ASSERT_TRUE(a);
  EXPECT_TRUE(pool.release(*a));
  EXPECT_FALSE(pool.release(*a));
  EXPECT_EQ(pool.badReleases(), 1u);
  // Had the second release gone through, the slot would be lent twice here.
  auto x = pool.acquire();
  auto y = pool.acquire();
  ASSERT_TRUE(x);
  ASSERT_TRUE(y);
  EXPECT_NE(x->index, y->index);
  EXPECT_FALSE(pool.acquire());
}

TEST(FramePool, ForeignRefIsRefused) {
  FramePool pool(2, ImageFormat{8, 8, 1});
  FramePool other(2, ImageFormat{8, 8, 1});
  auto ref = other.acquire();
  ASSERT_TRUE(ref);
  EXPECT_FALSE(pool.release(*ref));
  EXPECT_FALSE(pool.release(FrameRef{7, nullptr}));
  EXPECT_EQ(pool.badReleases(), 2u);
}

TEST(FramePool, SlotMemoryIsStableAcrossLends) {
  FramePool pool(1, ImageFormat{16, 16, 1});
  auto first = pool.acquire();
  ASSERT_TRUE(first);
  std::uint8_t* pixels = (*first)->pixels;
  pixels[0] = 42;
  ASSERT_TRUE(pool.release(*first));
  auto again = pool.acquire();
  ASSERT_TRUE(again);
  EXPECT_EQ((*again)->pixels, pixels);
  EXPECT_EQ((*again)->pixels[0], 42);
}

TEST(FramePool, RejectsBadFormat) {
  EXPECT_THROW(FramePool(0, ImageFormat{8, 8, 1}), std::invalid_argument);
  EXPECT_THROW(FramePool(2, ImageFormat{0, 8, 1}), std::invalid_argument);
  EXPECT_THROW(FramePool(2, ImageFormat{8, 8, 2}), std::invalid_argument);
}

}  // namespace
}  // namespace linenav::core
