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
// MB_written is the size of the recording one import leaves.
//
// cpu_ms_per_frame is the CPU of all the import's threads per frame: on a shared machine the
// wall-time rate shows the load, this shows the cost: 2000 / cpu_ms_per_frame is the rate
// the import reaches on two idle cores (its threads keep both busy).
//
// BM_ColourStages times each step of a colour frame on one thread (see there): where the
// time goes, and the encoders compared (time and bytes per frame).
//
// LINENAV_BENCH_IMPORT_FRAMES sets the sequence length (default 300). The frames go to
// $TMPDIR (default /tmp); the recordings are written beside them and removed.
#include <benchmark/benchmark.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sys/resource.h>
#include <unistd.h>

#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <functional>

#include "linenav/core/durable_file.hpp"
#include "linenav/drivers/camera/image_import.hpp"
#include "linenav/drivers/camera/image_import_png.hpp"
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
  double written = 0.0;
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(out)) {
    if (e.is_regular_file()) written += static_cast<double>(e.file_size());
  }
  fs::remove_all(out);
  state.counters["MB_written"] = 1e-6 * written;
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

// Where a colour frame's time goes, stage by stage on one thread (ms per frame, CPU time
// of this thread, so the load of a shared machine does not count): reading the file,
// decoding it in colour, the BGR->grey conversion, decoding it straight to grey (libpng's
// own conversion), and encoding the grey frame with the recorder's settings and with other
// zlib settings, with the bytes each writes per frame.
double threadCpuSeconds() {
  timespec t{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

void BM_ColourStages(benchmark::State& state) {
  const Sources& s = sources();
  const std::vector<fs::path> files = camera::listImages(s.colour);
  const int n = std::min<int>(static_cast<int>(files.size()), 100);
  // The recorder's encoder (encodeFrame: cv::imencode, libpng's adaptive filters, Z_RLE),
  // cv::imencode with other zlib settings, and the import's own (encodeGrayPng).
  using Encode = std::function<std::vector<std::uint8_t>(const cv::Mat&)>;
  const auto opencv = [](std::vector<int> params) -> Encode {
    return [params](const cv::Mat& g) {
      std::vector<std::uint8_t> png;
      cv::imencode(".png", g, png, params);
      return png;
    };
  };
  const auto own = [](camera::PngFilter f) -> Encode {
    return [f](const cv::Mat& g) { return camera::encodeGrayPng(g, f); };
  };
  struct Encoding {
    const char* name;
    Encode encode;
  };
  using camera::PngFilter;
  const std::vector<Encoding> encodings = {
      {"recorder", [](const cv::Mat& g) { return camera::encodeFrame(g); }},
      {"cv_l1", opencv({cv::IMWRITE_PNG_COMPRESSION, 1})},
      {"cv_l3", opencv({cv::IMWRITE_PNG_COMPRESSION, 3})},
      {"cv_huffman", opencv({cv::IMWRITE_PNG_STRATEGY, cv::IMWRITE_PNG_STRATEGY_HUFFMAN_ONLY})},
      {"own_none", own(PngFilter::none)},
      {"own_sub", own(PngFilter::sub)},
      {"own_up", own(PngFilter::up)},
      {"own_average", own(PngFilter::average)},
      {"own_paeth", own(PngFilter::paeth)},
  };
  double t_read = 0, t_decode = 0, t_grey = 0, t_decode_grey = 0, t_hash = 0;
  std::vector<double> t_enc(encodings.size(), 0.0);
  std::vector<double> bytes_enc(encodings.size(), 0.0);
  double source_bytes = 0;
  double differ = 0;
  for (auto _ : state) {
    for (int i = 0; i < n; ++i) {
      const fs::path& f = files[static_cast<std::size_t>(i)];
      double t0 = threadCpuSeconds();
      std::vector<std::uint8_t> bytes(fs::file_size(f));
      {
        std::FILE* in = std::fopen(f.c_str(), "rb");
        if (in == nullptr || std::fread(bytes.data(), 1, bytes.size(), in) != bytes.size()) {
          state.SkipWithError("cannot read a source frame");
          return;
        }
        std::fclose(in);
      }
      source_bytes += static_cast<double>(bytes.size());
      double t1 = threadCpuSeconds();
      t_read += t1 - t0;
      const cv::Mat bgr = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
      double t2 = threadCpuSeconds();
      t_decode += t2 - t1;
      cv::Mat grey;
      cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
      double t3 = threadCpuSeconds();
      t_grey += t3 - t2;
      const cv::Mat direct = cv::imdecode(bytes, cv::IMREAD_GRAYSCALE);
      double t4 = threadCpuSeconds();
      t_decode_grey += t4 - t3;
      // Largest per-pixel difference of libpng's grey from OpenCV's.
      cv::Mat diff;
      cv::absdiff(grey, direct, diff);
      double mx = 0;
      cv::minMaxLoc(diff, nullptr, &mx);
      differ = std::max(differ, mx);
      for (std::size_t e = 0; e < encodings.size(); ++e) {
        const double a = threadCpuSeconds();
        const std::vector<std::uint8_t> png = encodings[e].encode(grey);
        t_enc[e] += threadCpuSeconds() - a;
        bytes_enc[e] += static_cast<double>(png.size());
        if (cv::norm(cv::imdecode(png, cv::IMREAD_UNCHANGED), grey, cv::NORM_INF) != 0.0) {
          state.SkipWithError((std::string(encodings[e].name) + ": not lossless").c_str());
          return;
        }
        if (e == 0) {
          const double h = threadCpuSeconds();
          benchmark::DoNotOptimize(core::fnv1a64(png));
          t_hash += threadCpuSeconds() - h;
        }
      }
    }
  }
  const double k = 1e3 / (static_cast<double>(n) * static_cast<double>(state.iterations()));
  state.counters["read_ms"] = k * t_read;
  state.counters["decode_bgr_ms"] = k * t_decode;
  state.counters["bgr2grey_ms"] = k * t_grey;
  state.counters["decode_to_grey_ms"] = k * t_decode_grey;
  state.counters["hash_ms"] = k * t_hash;
  state.counters["source_kB"] = 1e-6 * k * source_bytes;  // k: 1e3 / frames
  state.counters["grey_max_diff"] = differ;
  for (std::size_t e = 0; e < encodings.size(); ++e) {
    state.counters[std::string("enc_") + encodings[e].name + "_ms"] = k * t_enc[e];
    state.counters[std::string("enc_") + encodings[e].name + "_kB"] = 1e-6 * k * bytes_enc[e];
  }
}

}  // namespace

// Arg: worker threads (2 = one per core of the target laptop).
// Rates over wall time: the import's threads and its waits for the disk are what it costs.
BENCHMARK(BM_ImportGreyPng)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();
BENCHMARK(BM_ImportColourPng)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();
BENCHMARK(BM_ColourStages)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_ImportBaseline)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();
BENCHMARK_MAIN();
