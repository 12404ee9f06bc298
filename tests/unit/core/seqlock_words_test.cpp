// The seqlock never hands a reader a torn snapshot.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "linenav/core/seqlock.hpp"

namespace linenav::core {
namespace {

struct Wide {
  std::uint64_t words[24];  // several cache lines: tearing would show
};

TEST(Seqlock, ReadersNeverSeeATornSnapshot) {
  Seqlock<Wide> lock;
  std::atomic<bool> done{false};
  std::uint64_t torn = 0;
  std::atomic<std::uint64_t> reads{0};
  std::thread reader([&] {
    while (!done.load(std::memory_order_acquire)) {
      const Wide w = lock.load();
      for (std::uint64_t v : w.words) {
        if (v != w.words[0]) {
          ++torn;
          break;
        }
      }
      reads.fetch_add(1, std::memory_order_relaxed);
    }
  });
  // Keep writing until the reader has overlapped with many writes (the machine is shared,
  // so the reader may start late).
  std::uint64_t i = 0;
  while (i < 200000 || reads.load(std::memory_order_relaxed) < 10000) {
    ++i;
    Wide w;
    for (auto& v : w.words) v = i;
    lock.store(w);
  }
  done.store(true, std::memory_order_release);
  reader.join();
  EXPECT_EQ(torn, 0u);
  EXPECT_GE(reads.load(), 10000u);
  EXPECT_EQ(lock.load().words[23], i);
  EXPECT_EQ(lock.version(), i + 1);  // the constructor's store plus ours
}

}  // namespace
}  // namespace linenav::core
