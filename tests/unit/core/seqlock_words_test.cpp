// SPDX-License-Identifier: MIT
// The seqlock never hands a reader a torn snapshot.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "linenav/core/seqlock.hpp"

namespace linenav::core {
namespace {

struct Wide {
  std::uint64_t words[24];  // several cache lines: tearing would show
};

// A snapshot mixes two writes when its words differ (every write fills them with one value).
bool isTorn(const Wide& w) {
  for (std::uint64_t v : w.words) {
    if (v != w.words[0]) return true;
  }
  return false;
}

TEST(Seqlock, TornSnapshotIsRecognised) {
  Wide w{};
  EXPECT_FALSE(isTorn(w));
  w.words[17] = 1;
  EXPECT_TRUE(isTorn(w));
}

TEST(Seqlock, ReadersNeverSeeATornSnapshot) {
  Seqlock<Wide> lock;
  std::atomic<bool> done{false};
  std::uint64_t torn = 0;
  // Reads that returned a newer write than the read before: each one overlapped the writer,
  // which is what gives a torn copy its chance. The check means something only if there
  // were many.
  std::atomic<std::uint64_t> fresh{0};
  std::thread reader([&] {
    std::uint64_t last = 0;
    while (!done.load(std::memory_order_acquire)) {
      const Wide w = lock.load();
      if (isTorn(w)) ++torn;
      if (w.words[0] != last) {
        last = w.words[0];
        fresh.fetch_add(1, std::memory_order_relaxed);
      }
    }
  });
  // Write until the reader has seen enough fresh snapshots, or give up after a bound (the
  // machine is shared, the reader may hardly run): then the test fails below as
  // inconclusive rather than passing without having checked.
  constexpr std::uint64_t kFreshWanted = 500;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  std::uint64_t i = 0;
  while (fresh.load(std::memory_order_relaxed) < kFreshWanted && std::chrono::steady_clock::now() < give_up) {
    ++i;
    Wide w;
    for (auto& v : w.words) v = i;
    lock.store(w);
  }
  done.store(true, std::memory_order_release);
  reader.join();
  EXPECT_EQ(torn, 0u);
  EXPECT_GE(fresh.load(), kFreshWanted) << "the reader overlapped too few writes (" << i << " written) to tell";
  EXPECT_EQ(lock.load().words[23], i);
  EXPECT_EQ(lock.version(), i + 1);  // the constructor's store plus ours
}

}  // namespace
}  // namespace linenav::core
