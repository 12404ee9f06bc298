// `linenav record import --images DIR --intrinsics FILE --out RECORDING [--rate HZ]
// [--poses DIR] [--threads N]`: an outside image sequence as a recording
// (drivers/camera/image_import.hpp), ready for `linenav map build` and `linenav localize`.
// `linenav record upgrade DIR`: a recording of an older format checked and brought to the
// current one (drivers/camera/recording.hpp).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <exception>
#include <string>

#include "command.hpp"
#include "linenav/drivers/camera/image_import.hpp"
#include "linenav/drivers/camera/recording.hpp"

namespace linenav::tools {

namespace {

// Progress on stderr: redrawn in place on a terminal at most 10 times a second, otherwise a
// plain line per tenth of the work, so a log never holds '\r'. (A local stand-in until the
// tools share one progress helper.)
class ImportProgress {
 public:
  ImportProgress() : terminal_(::isatty(STDERR_FILENO) == 1) {}
  void operator()(std::size_t done, std::size_t total) {
    const auto now = std::chrono::steady_clock::now();
    const double seconds = std::chrono::duration<double>(now - start_).count();
    const double rate = seconds > 0.0 ? static_cast<double>(done) / seconds : 0.0;
    if (terminal_) {
      if (done < total && now - last_ < std::chrono::milliseconds(100)) return;
      last_ = now;
      std::fprintf(stderr, "\rrecord import: %zu/%zu frames, %.0f frames/s%s", done, total, rate,
                   done == total ? "\n" : "");
    } else {
      const std::size_t tenth = total > 0 ? done * 10 / total : 10;
      if (tenth == last_tenth_ && done < total) return;
      last_tenth_ = tenth;
      std::fprintf(stderr, "record import: %zu/%zu frames, %.0f frames/s\n", done, total, rate);
    }
    std::fflush(stderr);
  }

 private:
  bool terminal_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_{};
  std::size_t last_tenth_ = 0;
};

}  // namespace

void register_record(CLI::App& app) {
  CLI::App& group = commandGroup(app, "record", "Make and convert recordings");
  auto* import = group.add_subcommand("import", "Turn a folder of images (PNG, JPEG, PGM) into a recording");
  static camera::ImportOptions options;
  static std::string images;
  static std::string intrinsics;
  static std::string out;
  static std::string poses;
  import->add_option("--images", images, "folder of images, ordered by name (numbers compare by value)")->required();
  import
      ->add_option("--intrinsics", intrinsics,
                   "calibration: OpenCV YAML/XML/JSON (cv::FileStorage, ROS camera_info) or the JSON of common "
                   "calibration scripts (camera_matrix/K, dist_coeffs/D, resolution)")
      ->required();
  import->add_option("--out", out, "recording directory to create (must not exist)")->required();
  import->add_option("--rate", options.rate_hz, "frame rate the images were taken at, Hz")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  import->add_option("--poses", poses,
                     "folder of 4x4 camera-to-world matrices (text), paired with the images by frame number");
  import->add_option("--threads", options.threads, "decode/encode threads (0: one per core)")
      ->capture_default_str()
      ->check(CLI::Range(0, 64));
  import->callback([] {
    options.images = images;
  options.intrinsics = intrinsics;
  options.out = out;
  options.poses = poses;
  ImportProgress progress;
  options.progress = [&progress](std::size_t done, std::size_t total) { progress(done, total); };
  try {
    const auto start = std::chrono::steady_clock::now();
    const camera::ImportResult r = camera::importImages(options);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const core::Intrinsics& K = r.intrinsics;
    std::printf("%lld frames (%dx%d) from %s -> %s in %.1f s (%.0f frames/s)\n", static_cast<long long>(r.frames),
                K.width, K.height, images.c_str(), out.c_str(), seconds,
                seconds > 0.0 ? static_cast<double>(r.frames) / seconds : 0.0);
    std::printf("  intrinsics fx %.2f fy %.2f cx %.2f cy %.2f (from %s)\n", K.fx, K.fy, K.cx, K.cy,
                r.calibration.matrix_key.c_str());
    std::printf("  distortion %s%s\n", camera::describeDistortion(r.calibration).c_str(),
                K.hasDistortion() ? ", kept: the extractor undistorts" : "");
    if (!r.calibration.ignored.empty()) {
      std::string keys;
      for (const std::string& k : r.calibration.ignored) keys += (keys.empty() ? "" : ", ") + k;
      std::printf("  calibration keys read past: %s\n", keys.c_str());
    }
    std::printf("  %lld frames stored as they were (8-bit grey PNG), %lld converted; %d threads, %d syncs\n",
                static_cast<long long>(r.copied), static_cast<long long>(r.encoded), r.threads, r.syncs);
    std::printf("  %s, %.3g Hz\n", r.poses ? "reference poses stored (poses.csv, ground-truth columns)" : "no poses",
                options.rate_hz);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "linenav record import: %s\n", e.what());
    exitWith(1);
  }
});

auto* upgrade = group.add_subcommand(
    "upgrade", "Check every frame of a recording of an older format and bring it to the current one in place");
static std::string upgrade_dir;
upgrade->add_option("DIR", upgrade_dir, "recording directory")->required();
upgrade->callback([] {
  try {
    const camera::UpgradeResult r = camera::upgradeRecording(upgrade_dir);
    std::printf("%s: %lld frames checked, format %d -> %d (frames, index and metadata now carry checksums)\n",
                upgrade_dir.c_str(), static_cast<long long>(r.frames), r.from_format, camera::kRecordingFormat);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "linenav record upgrade: %s\n", e.what());
    exitWith(1);
  }
});
}  // namespace linenav::tools

}  // namespace linenav::tools
