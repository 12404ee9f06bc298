// SPDX-License-Identifier: MIT
// Frames per second of the simulated camera's renderer at 640x480 gray (target >= 100 on
// one core for the corridor): poses walk along the world's centre line so every frame sees
// a different view, as in a teach run.
#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>

#include "linenav/drivers/sim/renderer.hpp"
#include "linenav/drivers/sim/world.hpp"

namespace {

using namespace linenav;

void renderWorld(benchmark::State& state, const char* name) {
  cv::setNumThreads(1);
  sim::Renderer renderer(sim::buildScene(sim::loadWorld(sim::findWorld(name))), sim::defaultIntrinsics());
  const sim::Path& path = renderer.scene().path;
  cv::Mat image(480, 640, CV_8UC1);
  double along = 0.0;
  for (auto _ : state) {
    const Eigen::Vector2d p = path.pointAt(along);
    const auto proj = path.project(path.pointAt(along + 0.01));
    renderer.render({p.x(), p.y(), proj.heading}, image);
    benchmark::DoNotOptimize(image.data);
    along += 0.05;
    if (along > path.length()) along = 0.0;
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_RenderCorridor(benchmark::State& state) { renderWorld(state, "corridor"); }
void BM_RenderRoom(benchmark::State& state) { renderWorld(state, "room"); }

}  // namespace

BENCHMARK(BM_RenderCorridor)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderRoom)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
