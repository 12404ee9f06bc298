// SPDX-License-Identifier: MIT
// linenav's SpscRing against boost::lockfree::spsc_queue in one binary and one run:
// throughput (items/s from a producer to a consumer on another pinned CPU) and
// round-trip latency (ping-pong through two rings). Names BM_RingLinenav* / BM_RingBoost*.
//
// The two bodies are one template, so they differ only in the queue: same item type
// (uint64), same usable capacity (1024), same pinning (producer CPU 0, consumer CPU 1),
// one item per call, a failed call simply retried, the same counters. Each queue lives in
// its own cache-line-aligned heap block with a line of padding either side, and the
// consumer sums into a local: before, boost's unaligned queue object shared lines with the
// benchmark's stack variables (the consumer's running sum among them) depending on where
// the stack landed, which made its figure bimodal from run to run.
//
// Counters: full = failed pushes per item (the producer waited for room), empty = failed
// pops per item (the consumer waited for data); they show which regime a run was in.
//
// Re-measure with (30 interleaved repetitions each; prefix `chrt -f 1` on a busy machine so
// the two pinned threads are not time-sliced with other work):
//   ./build/bench/bin/bench_ring --benchmark_filter=Throughput --benchmark_enable_random_interleaving=true
#include <benchmark/benchmark.h>

#include <atomic>
#include <boost/lockfree/spsc_queue.hpp>
#include <cstdint>
#include <chrono>
#include <memory>
#include <thread>

#include "linenav/core/spsc_ring.hpp"
#include "linenav/core/thread.hpp"

namespace {

using linenav::core::kCacheLine;

constexpr std::size_t kCapacity = 1024;
constexpr std::int64_t kItemsPerIteration = 1 << 20;

// The same two calls for both queues, so the loops below are identical.
struct alignas(kCacheLine) LinenavQueue {
  [[maybe_unused]] std::byte guard_before[kCacheLine];
  linenav::core::SpscRing<std::uint64_t> ring{kCapacity};
  [[maybe_unused]] std::byte guard_after[kCacheLine];
  bool push(std::uint64_t v) { return ring.tryPush(v); }
  bool pop(std::uint64_t& v) {
    auto got = ring.tryPop();
    if (!got) return false;
    v = *got;
    return true;
  }
};

struct alignas(kCacheLine) BoostQueue {
  [[maybe_unused]] std::byte guard_before[kCacheLine];
  // capacity<N>: N usable slots (boost keeps N + 1 internally), as ours.
  boost::lockfree::spsc_queue<std::uint64_t, boost::lockfree::capacity<kCapacity>> queue;
  [[maybe_unused]] std::byte guard_after[kCacheLine];
  bool push(std::uint64_t v) { return queue.push(v); }
  bool pop(std::uint64_t& v) { return queue.pop(v); }
};

void pinSelf(int cpu) { (void)linenav::core::configureCurrentThread({"", cpu, std::nullopt}); }

// Starts `body` on a thread pinned to CPU 1 and returns once it runs there. The wait sleeps
// rather than spins: the new thread starts on its creator's CPU, and under SCHED_FIFO (e.g.
// `chrt -f 1` to measure on a busy machine) a spinning creator would never let it run.
template <typename Body>
std::thread startPinned(Body body) {
  auto ready = std::make_shared<std::atomic<bool>>(false);
  std::thread t([ready, body = std::move(body)]() mutable {
    pinSelf(1);
    ready->store(true, std::memory_order_release);
    body();
  });
  while (!ready->load(std::memory_order_acquire)) std::this_thread::sleep_for(std::chrono::microseconds(100));
  return t;
}

template <typename Queue>
void throughput(benchmark::State& state) {
  pinSelf(0);
  std::uint64_t full = 0;
  std::uint64_t empty = 0;
  for (auto _ : state) {
    state.PauseTiming();  // a fresh queue and consumer per iteration, not timed
    auto q = std::make_unique<Queue>();
    std::uint64_t sum = 0;
    std::uint64_t consumer_empty = 0;
    auto go = std::make_unique<std::atomic<bool>>(false);  // its own allocation, off the queue's lines
    std::thread consumer = startPinned([&q, &sum, &consumer_empty, &go] {
      while (!go->load(std::memory_order_acquire)) {
      }
      std::uint64_t v = 0;
      std::uint64_t local = 0;
      std::uint64_t misses = 0;
      for (std::int64_t i = 0; i < kItemsPerIteration;) {
        if (q->pop(v)) {
          local += v;
          ++i;
        } else {
          ++misses;
        }
      }
      sum = local;  // once, after the loop: no shared line written per item
      consumer_empty = misses;
    });
    state.ResumeTiming();
    go->store(true, std::memory_order_release);
    std::uint64_t misses = 0;
    for (std::int64_t i = 0; i < kItemsPerIteration;) {
      if (q->push(static_cast<std::uint64_t>(i))) {
        ++i;
      } else {
        ++misses;
      }
    }
    consumer.join();
    constexpr auto n = static_cast<std::uint64_t>(kItemsPerIteration);
    if (sum != n * (n - 1) / 2) state.SkipWithError("items lost or corrupted");
    full += misses;
    empty += consumer_empty;
    benchmark::DoNotOptimize(sum);
  }
  const auto items = static_cast<double>(state.iterations() * kItemsPerIteration);
  state.SetItemsProcessed(state.iterations() * kItemsPerIteration);
  state.counters["full"] = static_cast<double>(full) / items;
  state.counters["empty"] = static_cast<double>(empty) / items;
}

template <typename Queue>
void roundTrip(benchmark::State& state) {
  pinSelf(0);
  auto ping = std::make_unique<Queue>();
  auto pong = std::make_unique<Queue>();
  auto stop = std::make_unique<std::atomic<bool>>(false);  // its own allocation, off the queues' lines
  std::thread echo = startPinned([&] {
    std::uint64_t v = 0;
    while (!stop->load(std::memory_order_relaxed)) {
      if (ping->pop(v)) {
        while (!pong->push(v)) {
        }
      }
    }
  });
  std::uint64_t v = 0;
  for (auto _ : state) {
    while (!ping->push(1)) {
    }
    while (!pong->pop(v)) {
    }
  }
  stop->store(true);
  echo.join();
  state.SetLabel("time per iteration = one round trip");
}

void BM_RingLinenavThroughput(benchmark::State& s) { throughput<LinenavQueue>(s); }
void BM_RingBoostThroughput(benchmark::State& s) { throughput<BoostQueue>(s); }
void BM_RingLinenavRoundTrip(benchmark::State& s) { roundTrip<LinenavQueue>(s); }
void BM_RingBoostRoundTrip(benchmark::State& s) { roundTrip<BoostQueue>(s); }

BENCHMARK(BM_RingLinenavThroughput)->Unit(benchmark::kMillisecond)->UseRealTime()->Repetitions(30);
BENCHMARK(BM_RingBoostThroughput)->Unit(benchmark::kMillisecond)->UseRealTime()->Repetitions(30);
BENCHMARK(BM_RingLinenavRoundTrip)->Unit(benchmark::kNanosecond)->UseRealTime()->Repetitions(10);
BENCHMARK(BM_RingBoostRoundTrip)->Unit(benchmark::kNanosecond)->UseRealTime()->Repetitions(10);

}  // namespace

BENCHMARK_MAIN();
