// SPDX-License-Identifier: MIT
// LatencyHistogram quantiles land within one bucket (~10%) of the exact value.
#include "linenav/core/latency_histogram.hpp"

#include <gtest/gtest.h>

namespace linenav::core {
namespace {

TEST(LatencyHistogram, QuantilesWithinOneBucketOfExact) {
  LatencyHistogram h;
  // 1..1000 ms uniformly: exact p50 = 500 ms, p99 = 990 ms.
  for (int i = 1; i <= 1000; ++i) h.record(i * 1e-3);
  EXPECT_EQ(h.count(), 1000u);
  EXPECT_NEAR(h.quantile(0.5), 0.5, 0.5 * 0.1);
  EXPECT_NEAR(h.quantile(0.99), 0.99, 0.99 * 0.1);
  EXPECT_GE(h.quantile(0.5), 0.5);  // an upper bound
  EXPECT_DOUBLE_EQ(h.max(), 1.0);
  EXPECT_DOUBLE_EQ(h.last(), 1.0);
  EXPECT_LE(h.quantile(1.0), h.max());
}

TEST(LatencyHistogram, EmptyAndOutOfRangeValues) {
  LatencyHistogram h;
  EXPECT_EQ(h.quantile(0.5), 0.0);
  h.record(1e-9);   // underflow bucket
  h.record(1e4);    // overflow bucket
  EXPECT_EQ(h.count(), 2u);
  EXPECT_DOUBLE_EQ(h.max(), 1e4);
  h.reset();
  EXPECT_EQ(h.count(), 0u);
}

}  // namespace
}  // namespace linenav::core
