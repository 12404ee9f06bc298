// `linenav demo`: until navigation lands (issue #5) this runs the most end-to-end thing
// that exists, the core runtime skeleton: three pinned threads joined by SpscRings, frames
// lent from a FramePool, and reports honestly what it did.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <vector>

#include "linenav/core/clock.hpp"
#include "linenav/core/frame_pool.hpp"
#include "linenav/core/spsc_ring.hpp"
#include "linenav/core/thread.hpp"

namespace linenav::tools {

namespace {

struct Summary {
  std::uint64_t sum = 0;
  core::Timestamp capture{};
};

int runSkeletonDemo(int frames, double fps) {
  using namespace linenav::core;
  FramePool pool(8, ImageFormat{640, 480, 1});
  SpscRing<FrameRef> frames_ring(4);
  SpscRing<Summary> summaries(4);
  std::atomic<bool> done{false};
  std::vector<double> latencies_ms;
  latencies_ms.reserve(static_cast<std::size_t>(frames));
  std::uint64_t produced = 0;
  std::uint64_t consumed = 0;

  std::jthread acquire = startThread({"demo-acquire", 0, std::nullopt}, [&](std::stop_token) {
    PeriodicTimer timer(fromSeconds(1.0 / fps));
    for (int i = 0; i < frames; ++i) {
      timer.wait();
      auto ref = pool.acquire();
      if (!ref) continue;
      // A moving gradient stands in for a camera image.
      std::uint8_t* p = (*ref)->pixels;
      for (int y = 0; y < 480; ++y) {
        for (int x = 0; x < 640; ++x) p[y * 640 + x] = static_cast<std::uint8_t>(x + y + i);
      }
      (*ref)->sequence = static_cast<std::uint64_t>(i);
      (*ref)->capture_time = now();
      if (frames_ring.tryPush(*ref)) ++produced;
    }
    done.store(true, std::memory_order_release);
  });
  std::jthread extract = startThread({"demo-extract", 1, std::nullopt}, [&](std::stop_token) {
    while (!done.load(std::memory_order_acquire) || !frames_ring.empty()) {
      auto latest = frames_ring.popLatest();
      if (!latest.item) {
        sleepUntil(now() + std::chrono::milliseconds(1));
        continue;
      }
      const FrameRef ref = *latest.item;
      Summary s;
      for (std::size_t k = 0; k < ref->format.bytes(); ++k) s.sum += ref->pixels[k];
      s.capture = ref->capture_time;
      if (!pool.release(ref)) std::fprintf(stderr, "demo: bad release\n");
      (void)summaries.tryPush(s);
    }
  });
  while (!done.load(std::memory_order_acquire) || !summaries.empty() || !frames_ring.empty()) {
    if (auto s = summaries.tryPop()) {
      latencies_ms.push_back(toSeconds(now() - s->capture) * 1e3);
      ++consumed;
    } else {
      sleepUntil(now() + std::chrono::milliseconds(1));
    }
  }
  acquire.join();
  extract.join();
  while (auto s = summaries.tryPop()) {
    latencies_ms.push_back(toSeconds(now() - s->capture) * 1e3);
    ++consumed;
  }
  std::sort(latencies_ms.begin(), latencies_ms.end());
  const double p50 = latencies_ms.empty() ? 0.0 : latencies_ms[latencies_ms.size() / 2];
  const double mx = latencies_ms.empty() ? 0.0 : latencies_ms.back();
  std::printf(
      "linenav demo: navigation (issue #5) is not built yet, so this ran the core runtime skeleton only.\n"
      "  %d synthetic 640x480 frames at %.0f fps: acquire thread -> ring -> extract thread -> ring -> main\n"
      "  frames delivered %llu, summarised %llu, skipped as stale %llu, ring drops %llu, pool exhausted %llu\n"
      "  capture-to-summary latency: p50 %.2f ms, max %.2f ms\n",
      frames, fps, static_cast<unsigned long long>(produced), static_cast<unsigned long long>(consumed),
      static_cast<unsigned long long>(frames_ring.skipped()),
      static_cast<unsigned long long>(frames_ring.dropped() + summaries.dropped()),
      static_cast<unsigned long long>(pool.exhausted()), p50, mx);
  return 0;
}

}  // namespace

void register_demo(CLI::App& app) {
  auto* cmd = app.add_subcommand("demo", "Run the end-to-end demo in the simulated world");
  static int frames = 90;
  static double fps = 30.0;
  cmd->add_option("--frames", frames, "frames to push through")->capture_default_str();
  cmd->add_option("--fps", fps, "frame rate")->capture_default_str();
  cmd->callback([] {
    const int rc = runSkeletonDemo(frames, fps);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace linenav::tools
