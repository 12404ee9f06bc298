// SPDX-License-Identifier: MIT
// Frames per second of `linenav record import` (camera::importImages) for 640x480 PNG
// sequences: rendered corridor frames (realistic texture and compression, each frame a
// different view) stored once as 8-bit grey PNG and once as colour PNG, imported into a new
// recording per iteration with its full durability (Durability::batch: one syncfs per batch
// and the final ones). Target: >= 150 frames/s.
//
// BM_ImportBaseline reproduces the import as it was before batching (c7086af): one thread,
// every frame decoded and re-encoded, and each frame fsynced, renamed and its directory and
// index fsynced (Durability::per_frame): the "before" figure on the same machine, same data.
//
// cpu_ms_per_frame is the CPU of all the import's threads per frame: on a shared machine the
// wall-time rate shows the load, this shows the cost.
//
// LINENAV_BENCH_IMPORT_FRAMES sets the sequence length (default 300). The frames go to
// $TMPDIR (default /tmp); the recordings are written beside them and removed.
#include <benchmark/benchmark.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "linenav/drivers/camera/image_import.hpp"
#include "linenav/drivers/camera/recording.hpp"
#include "linenav/drivers/sim/renderer.hpp"
#include "linenav/drivers/sim/world.hpp"

namespace {

using namespace linenav;
namespace fs = std::filesystem;

int frameCount() {
  const char* env = std::getenv("LINENAV_BENCH_IMPORT_FRAMES");
  return env != nullptr ? std::max(10, std::atoi(env)) : 300;
}

// The source sequences, rendered once per process.
struct Sources {
  fs::path root;
  fs::path grey;
  fs::path colour;
  fs::path intrinsics;
  int frames = 0;

  Sources() {
    root = fs::temp_directory_path() / ("linenav-bench-import-" + std::to_string(::getpid()));
    grey = root / "grey";
    colour = root / "colour";
    fs::create_directories(grey);
    fs::create_directories(colour);
    frames = frameCount();
    sim::Renderer renderer(sim::buildScene(sim::loadWorld(sim::findWorld("corridor"))), sim::defaultIntrinsics());
    const sim::Path& path = renderer.scene().path;
    cv::Mat image(480, 640, CV_8UC1);
    cv::Mat bgr;
    cv::Mat noise(480, 640, CV_8UC3);
    cv::RNG rng(5);
    for (int i = 0; i < frames; ++i) {
      const double along = std::fmod(0.03 * i, path.length() - 0.1);
      const auto proj = path.project(path.pointAt(along + 0.01));
      const Eigen::Vector2d p = path.pointAt(along);
      renderer.render({p.x(), p.y(), proj.heading}, image);
      char name[32];
      std::snprintf(name, sizeof name, "frame_%05d.png", i);
      cv::imwrite((grey / name).string(), image);
      // A colour camera's frame: the grey structure with a tint and per-channel sensor noise.
      cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
      rng.fill(noise, cv::RNG::NORMAL, cv::Scalar(4, 0, 8), cv::Scalar(2, 2, 2));
      cv::add(bgr, noise, bgr);
      cv::imwrite((colour / name).string(), bgr);
    }
    const core::Intrinsics k = sim::defaultIntrinsics();
    intrinsics = root / "calib.json";
    std::FILE* f = std::fopen(intrinsics.c_str(), "w");
    std::fprintf(f,
                 "{\"camera_matrix\": [[%.6f, 0, %.6f], [0, %.6f, %.6f], [0, 0, 1]], \"dist_coeffs\": [0, 0, 0, 0, 0]}",
                 k.fx, k.cx, k.fy, k.cy);
    std::fclose(f);
  }
  ~Sources() {
    std::error_code ec;
    fs::remove_all(root, ec);
  }
};

const Sources& sources() {
  static const Sources s;
  return s;
}

// CPU seconds of the whole process (every thread), user and system: what the import costs
// whatever else the machine runs.
double processCpuSeconds() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

void importFrom(benchmark::State& state, const fs::path& images) {
  const Sources& s = sources();
  const fs::path out = s.root / "rec";
  std::int64_t frames = 0;
  camera::ImportResult last;
  double cpu = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    fs::remove_all(out);
    state.ResumeTiming();
    const double cpu0 = processCpuSeconds();
    camera::ImportOptions o;
    o.images = images;
    o.intrinsics = s.intrinsics;
    o.out = out;
    o.threads = static_cast<int>(state.range(0));
    last = camera::importImages(o);
    cpu += processCpuSeconds() - cpu0;
    frames += last.frames;
  }
  fs::remove_all(out);
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
  state.counters["cpu_ms_per_frame"] = 1e3 * cpu / static_cast<double>(frames);
  state.counters["copied"] = static_cast<double>(last.copied);
  state.counters["syncs"] = last.syncs;
}

void BM_ImportGreyPng(benchmark::State& state) {
  importFrom(state, sources().grey);
}
void BM_ImportColourPng(benchmark::State& state) {
  importFrom(state, sources().colour);
}

// The import before batching, frame by frame: decode, grey, encode (level 3), per-frame
// fsyncs.
void BM_ImportBaseline(benchmark::State& state) {
  const Sources& s = sources();
  const fs::path out = s.root / "baseline";
  const std::vector<fs::path> files = camera::listImages(s.grey);
  const int n = std::min<int>(static_cast<int>(files.size()), 100);
  std::int64_t frames = 0;
  double cpu = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    fs::remove_all(out);
    state.ResumeTiming();
    const double cpu0 = processCpuSeconds();
    camera::RecordingWriter writer(out.string(), camera::Durability::per_frame);
    for (int i = 0; i < n; ++i) {
      const cv::Mat img = cv::imread(files[static_cast<std::size_t>(i)].string(), cv::IMREAD_UNCHANGED);
      camera::RecordingRow row;
      row.capture_ns = i * 100'000'000LL;
      // As the recorder encoded before: zlib level 3, default strategy.
      std::vector<std::uint8_t> png;
      cv::imencode(".png", img, png, {cv::IMWRITE_PNG_COMPRESSION, 3});
      writer.writeEncoded(png, row);
    }
    camera::RecordingMeta meta;
    meta.intrinsics = sim::defaultIntrinsics();
    writer.finish(meta);
    cpu += processCpuSeconds() - cpu0;
    frames += n;
  }
  fs::remove_all(out);
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
  state.counters["cpu_ms_per_frame"] = 1e3 * cpu / static_cast<double>(frames);
}

}  // namespace

// Arg: worker threads (2 = one per core of the target laptop).
// Rates over wall time: the import's threads and its waits for the disk are what it costs.
BENCHMARK(BM_ImportGreyPng)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();
BENCHMARK(BM_ImportColourPng)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();
BENCHMARK(BM_ImportBaseline)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();
BENCHMARK_MAIN();
