// SPDX-License-Identifier: MIT
// Per-frame vision costs on 640x480 synthetic corridor images with about 300 lines, one thread:
// detection, description (our FastLbd and OpenCV's LBD side by side), two- and three-view
// matching, trifocal RANSAC, and the whole navigation frame (detect + describe + match against
// I_P, I_N, I_NN + RANSAC). Counters report lines and matches so the figures can be judged.
#include <benchmark/benchmark.h>

#include <ctime>
#include <numbers>
#include <opencv2/core.hpp>

#include "linenav/pipeline/features/features.hpp"
#include "linenav/pipeline/matching/match.hpp"
#include "synthetic_corridor.hpp"

namespace {

using namespace linenav;

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr int kRectsPerWall = 70;  // about 300 detected lines per image

struct Fixture {
  std::array<cv::Mat, 4> images;  // I_P, I_N, I_NN key images and the current image I_a
  std::array<features::Features, 4> f;

  explicit Fixture(features::DescriptorKind kind) {
    const auto scene = testing::makeCorridor(3, kRectsPerWall);
    const auto K = testing::corridorIntrinsics();
    // I_a sits between I_P and I_N, 0.3 m and 5 degrees from each neighbour.
    const double at[4][2] = {{0.0, 0.0}, {0.6, 10.0}, {0.9, 15.0}, {0.3, 5.0}};
    features::ExtractorOptions o;
    o.descriptor = kind;
    features::Extractor ex(K, o);
    for (int k = 0; k < 4; ++k) {
      images[k] = testing::render(scene, testing::robotPose(at[k][0], at[k][1] * kDeg, 0.02 * k), K, 2.0,
                                  static_cast<std::uint64_t>(k + 1));
      ex.extract(images[k], f[k]);
    }
  }
};

const Fixture& fixture(features::DescriptorKind kind = features::DescriptorKind::FastLbd) {
  static const Fixture fast(features::DescriptorKind::FastLbd);
  static const Fixture opencv(features::DescriptorKind::OpenCvLbd);
  return kind == features::DescriptorKind::FastLbd ? fast : opencv;
}

features::ExtractorOptions optionsFor(features::DescriptorKind kind) {
  features::ExtractorOptions o;
  o.descriptor = kind;
  return o;
}

void BM_Detect(benchmark::State& state) {
  const Fixture& fx = fixture();
  features::Extractor ex(testing::corridorIntrinsics());
  features::Features f;
  for (auto _ : state) {
    ex.detect(fx.images[3], f);
    benchmark::DoNotOptimize(f.segments.data());
  }
  state.counters["lines"] = static_cast<double>(f.size());
}
BENCHMARK(BM_Detect)->Unit(benchmark::kMillisecond);

template <features::DescriptorKind Kind>
void describeBench(benchmark::State& state) {
  const Fixture& fx = fixture();
  features::Extractor ex(testing::corridorIntrinsics(), optionsFor(Kind));
  features::Features f;
  ex.detect(fx.images[3], f);
  double pixels = 0.0;
  for (const auto& s : f.segments) pixels += s.length;
  for (auto _ : state) {
    ex.describe(fx.images[3], f);
    benchmark::DoNotOptimize(f.descriptors.data);
  }
  state.counters["lines"] = static_cast<double>(f.size());
  state.counters["line_px"] = pixels;
}
void BM_Describe(benchmark::State& state) { describeBench<features::DescriptorKind::FastLbd>(state); }
void BM_DescribeOpenCvLbd(benchmark::State& state) { describeBench<features::DescriptorKind::OpenCvLbd>(state); }
BENCHMARK(BM_Describe)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DescribeOpenCvLbd)->Unit(benchmark::kMillisecond);

void BM_Match2(benchmark::State& state) {
  const Fixture& fx = fixture();
  matching::Matcher m;
  std::vector<matching::Match> out;
  for (auto _ : state) {
    m.match2(fx.f[3], fx.f[1], out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["lines_a"] = static_cast<double>(fx.f[3].size());
  state.counters["lines_b"] = static_cast<double>(fx.f[1].size());
  state.counters["matches"] = static_cast<double>(out.size());
}
BENCHMARK(BM_Match2)->Unit(benchmark::kMillisecond);

void BM_Match3(benchmark::State& state) {
  const Fixture& fx = fixture();
  matching::Matcher m;
  std::vector<matching::TripletMatch> out;
  for (auto _ : state) {
    m.match3(fx.f[3], fx.f[1], fx.f[2], out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["triplets"] = static_cast<double>(out.size());
}
BENCHMARK(BM_Match3)->Unit(benchmark::kMillisecond);

matching::RansacOptions navigationRansac() {
  matching::RansacOptions o;
  o.threshold_px = 2.0;
  o.focal_px = testing::corridorIntrinsics().fx;
  return o;
}

// The navigation's RANSAC on the corridor frames' triplets; the argument says how far it
// refines: 0 linear refits only, 1 the final geometric refinement of the best hypothesis, 2
// (the default) the geometric refinement of the best candidates (RansacOptions).
void BM_TrifocalRansac(benchmark::State& state) {
  const Fixture& fx = fixture();
  matching::Matcher m;
  std::vector<matching::TripletMatch> t;
  m.match3(fx.f[3], fx.f[1], fx.f[2], t);
  const auto lines = matching::lineTriplets(fx.f[3], fx.f[1], fx.f[2], t);
  matching::RansacOptions options = navigationRansac();
  options.refine = state.range(0) >= 1;
  options.local_optimization = state.range(0) >= 2;
  double ratio = 0.0;
  int iterations = 0;
  int refined = 0;
  for (auto _ : state) {
    const auto r = matching::ransacTrifocal(lines, options);
    if (!r) {
      state.SkipWithError("RANSAC found no tensor");
      return;
    }
    ratio = r->inlier_ratio;
    iterations = r->iterations;
    refined = r->local_optimizations;
  }
  state.counters["triplets"] = static_cast<double>(lines.size());
  state.counters["inlier_ratio"] = ratio;
  state.counters["iterations"] = iterations;
  state.counters["refined"] = refined;
}
BENCHMARK(BM_TrifocalRansac)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// One navigation frame: features of I_a, its matches with I_P, I_N and I_NN (the I_N / I_NN
// pair through the three-view chain), and the trifocal check of the three-view matches.
template <features::DescriptorKind Kind>
void navigationBench(benchmark::State& state) {
  const Fixture& fx = fixture(Kind);
  features::Extractor ex(testing::corridorIntrinsics(), optionsFor(Kind));
  matching::Matcher m;
  features::Features cur;
  std::vector<matching::Match> to_p;
  std::vector<matching::TripletMatch> t;
  std::size_t matched = 0;
  double ratio = 0.0;
  for (auto _ : state) {
    ex.extract(fx.images[3], cur);
    m.match2(cur, fx.f[0], to_p);
    m.match3(cur, fx.f[1], fx.f[2], t);
    const auto lines = matching::lineTriplets(cur, fx.f[1], fx.f[2], t);
    const auto r = matching::ransacTrifocal(lines, navigationRansac());
    matched = to_p.size() + t.size();
    ratio = r ? r->inlier_ratio : 0.0;
  }
  state.counters["lines"] = static_cast<double>(cur.size());
  state.counters["matches_P"] = static_cast<double>(to_p.size());
  state.counters["triplets_N_NN"] = static_cast<double>(t.size());
  state.counters["inlier_ratio"] = ratio;
  benchmark::DoNotOptimize(matched);
}
// The navigation frame with each stage timed on the thread's CPU clock, so the stages' sum can
// be compared with the whole (and with the stand-alone stage benchmarks) in one run.
double threadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void BM_NavigationFrameStages(benchmark::State& state) {
  const Fixture& fx = fixture();
  features::Extractor ex(testing::corridorIntrinsics());
  matching::Matcher m;
  features::Features cur;
  std::vector<matching::Match> to_p;
  std::vector<matching::TripletMatch> t;
  std::array<double, 6> spent{};
  int iterations = 0;
  for (auto _ : state) {
    double t0 = threadCpuSeconds();
    auto lap = [&](std::size_t k) {
      const double t1 = threadCpuSeconds();
      spent[k] += t1 - t0;
      t0 = t1;
    };
    ex.detect(fx.images[3], cur);
    lap(0);
    ex.describe(fx.images[3], cur);
    lap(1);
    m.match2(cur, fx.f[0], to_p);
    lap(2);
    m.match3(cur, fx.f[1], fx.f[2], t);
    lap(3);
    const auto lines = matching::lineTriplets(cur, fx.f[1], fx.f[2], t);
    lap(4);
    const auto r = matching::ransacTrifocal(lines, navigationRansac());
    lap(5);
    iterations = r ? r->iterations : 0;
    benchmark::DoNotOptimize(r);
  }
  const double per = 1e3 / static_cast<double>(std::max<benchmark::IterationCount>(state.iterations(), 1));
  const char* names[6] = {"detect_ms", "describe_ms", "match2_P_ms", "match3_ms", "triplets_ms", "ransac_ms"};
  for (std::size_t k = 0; k < spent.size(); ++k) state.counters[names[k]] = spent[k] * per;
  state.counters["ransac_iterations"] = iterations;
}
BENCHMARK(BM_NavigationFrameStages)->Unit(benchmark::kMillisecond);

void BM_NavigationFrame(benchmark::State& state) { navigationBench<features::DescriptorKind::FastLbd>(state); }
void BM_NavigationFrameOpenCvLbd(benchmark::State& state) {
  navigationBench<features::DescriptorKind::OpenCvLbd>(state);
}
BENCHMARK(BM_NavigationFrame)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_NavigationFrameOpenCvLbd)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  // Single thread, as on the pipeline's pinned extract/match stages.
  cv::setNumThreads(1);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
