// linenav's SpscRing against boost::lockfree::spsc_queue in one binary and one run:
// throughput (items/s from a producer to a consumer on another pinned CPU) and
// round-trip latency (ping-pong through two rings). Names BM_RingLinenav* / BM_RingBoost*.
#include <benchmark/benchmark.h>

#include <atomic>
#include <boost/lockfree/spsc_queue.hpp>
#include <cstdint>
#include <thread>

#include "linenav/core/spsc_ring.hpp"
#include "linenav/core/thread.hpp"

namespace {

constexpr std::size_t kCapacity = 1024;
constexpr std::int64_t kItemsPerIteration = 1 << 20;

// The same two calls for both queues, so the loops below are identical.
struct LinenavQueue {
  linenav::core::SpscRing<std::uint64_t> ring{kCapacity};
  bool push(std::uint64_t v) { return ring.tryPush(v); }
  bool pop(std::uint64_t& v) {
    auto got = ring.tryPop();
    if (!got) return false;
    v = *got;
    return true;
  }
};

struct BoostQueue {
  // Boost stores capacity + 1 slots internally; the usable capacity matches ours.
  boost::lockfree::spsc_queue<std::uint64_t, boost::lockfree::capacity<kCapacity>> queue;
  bool push(std::uint64_t v) { return queue.push(v); }
  bool pop(std::uint64_t& v) { return queue.pop(v); }
};

void pinSelf(int cpu) { (void)linenav::core::configureCurrentThread({"", cpu, std::nullopt}); }

template <typename Queue>
void throughput(benchmark::State& state) {
  pinSelf(0);
  for (auto _ : state) {
    Queue q;
    std::uint64_t sum = 0;
    std::thread consumer([&] {
      pinSelf(1);
      std::uint64_t v = 0;
      for (std::int64_t i = 0; i < kItemsPerIteration;) {
        if (q.pop(v)) {
          sum += v;
          ++i;
        }
      }
    });
    for (std::int64_t i = 0; i < kItemsPerIteration;) {
      if (q.push(static_cast<std::uint64_t>(i))) ++i;
    }
    consumer.join();
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() * kItemsPerIteration);
}

template <typename Queue>
void roundTrip(benchmark::State& state) {
  pinSelf(0);
  Queue ping;
  Queue pong;
  std::atomic<bool> stop{false};
  std::thread echo([&] {
    pinSelf(1);
    std::uint64_t v = 0;
    while (!stop.load(std::memory_order_relaxed)) {
      if (ping.pop(v)) {
        while (!pong.push(v)) {
        }
      }
    }
  });
  std::uint64_t v = 0;
  for (auto _ : state) {
    while (!ping.push(1)) {
    }
    while (!pong.pop(v)) {
    }
  }
  stop.store(true);
  echo.join();
  state.SetLabel("time per iteration = one round trip");
}

void BM_RingLinenavThroughput(benchmark::State& s) { throughput<LinenavQueue>(s); }
void BM_RingBoostThroughput(benchmark::State& s) { throughput<BoostQueue>(s); }
void BM_RingLinenavRoundTrip(benchmark::State& s) { roundTrip<LinenavQueue>(s); }
void BM_RingBoostRoundTrip(benchmark::State& s) { roundTrip<BoostQueue>(s); }

BENCHMARK(BM_RingLinenavThroughput)->Unit(benchmark::kMillisecond)->UseRealTime()->Repetitions(5);
BENCHMARK(BM_RingBoostThroughput)->Unit(benchmark::kMillisecond)->UseRealTime()->Repetitions(5);
BENCHMARK(BM_RingLinenavRoundTrip)->Unit(benchmark::kNanosecond)->UseRealTime()->Repetitions(5);
BENCHMARK(BM_RingBoostRoundTrip)->Unit(benchmark::kNanosecond)->UseRealTime()->Repetitions(5);

}  // namespace

BENCHMARK_MAIN();
