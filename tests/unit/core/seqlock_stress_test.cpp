// Seqlock: a reader never sees a torn snapshot while a writer stores continuously.
#include "linenav/core/seqlock.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

namespace linenav::core {
namespace {

struct Snapshot {
  std::uint64_t a;
  double b[6];
  std::uint64_t check;  // a * 3 + 1, so a mixed read shows
};

TEST(Seqlock, ReaderNeverSeesATornSnapshot) {
  Seqlock<Snapshot> lock;
  std::atomic<bool> stop{false};
  std::thread writer([&] {
    for (std::uint64_t i = 1; !stop.load(std::memory_order_relaxed); ++i) {
      Snapshot s{i, {double(i), double(i), double(i), double(i), double(i), double(i)}, i * 3 + 1};
      lock.store(s);
    }
  });
  std::uint64_t torn = 0;
  std::uint64_t last = 0;
  std::uint64_t backwards = 0;
  for (int k = 0; k < 200000; ++k) {
    const Snapshot s = lock.load();
    if (s.a == 0) continue;  // initial value
    if (s.check != s.a * 3 + 1) ++torn;
    for (double x : s.b) {
      if (x != double(s.a)) ++torn;
    }
    if (s.a < last) ++backwards;
    last = s.a;
  }
  stop = true;
  writer.join();
  EXPECT_EQ(torn, 0u);
  EXPECT_EQ(backwards, 0u);
  EXPECT_GT(last, 0u);
}

}  // namespace
}  // namespace linenav::core
