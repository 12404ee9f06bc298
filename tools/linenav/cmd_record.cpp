// SPDX-License-Identifier: MIT
// `linenav record import --images DIR --intrinsics FILE --out RECORDING [--rate HZ]
// [--poses DIR] [--threads N]`: an outside image sequence as a recording
// (drivers/camera/image_import.hpp), ready for `linenav map build` and `linenav localize`.
// `linenav record upgrade DIR`: a recording of an older format checked and brought to the
// current one (drivers/camera/recording.hpp).
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <exception>
#include <optional>
#include <string>

#include "command.hpp"
#include "linenav/drivers/camera/image_import.hpp"
#include "linenav/drivers/camera/recording.hpp"

namespace linenav::tools {

void register_record(CLI::App& app) {
  CLI::App& group = commandGroup(app, "record", "Make and convert recordings");
  auto* import = group.add_subcommand("import", "Turn a folder of images (PNG, JPEG, PGM) into a recording");
  static camera::ImportOptions options;
  static std::string images;
  static std::string intrinsics;
  static std::string out;
  static std::string poses;
  static bool json = false;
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
  addJsonFlag(import, json);
  import->callback([] {
    options.images = images;
  options.intrinsics = intrinsics;
  options.out = out;
  options.poses = poses;
  try {
    std::optional<Progress> progress;  // from the first frame on, when the total is known
    options.progress = [&progress](std::size_t done, std::size_t total) {
      if (!progress) progress.emplace("record import", static_cast<double>(total), "frames");
      progress->update(static_cast<double>(done));
    };
    const auto start = std::chrono::steady_clock::now();
    const camera::ImportResult r = camera::importImages(options);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (progress) progress->finish();
    const core::Intrinsics& K = r.intrinsics;
    if (json) {
      printJson({{"images", images},
                 {"recording", out},
                 {"frames", r.frames},
                 {"seconds", seconds},
                 {"intrinsics", toJson(K)},
                 {"intrinsics_from", r.calibration.matrix_key},
                 {"distortion", camera::describeDistortion(r.calibration)},
                 {"distortion_kept", K.hasDistortion()},
                 {"calibration_keys_ignored", r.calibration.ignored},
                 {"copied", r.copied},
                 {"encoded", r.encoded},
                 {"threads", r.threads},
                 {"syncs", r.syncs},
                 {"poses", r.poses},
                 {"rate_hz", options.rate_hz}});
      return;
    }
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
static bool upgrade_json = false;
upgrade->add_option("DIR", upgrade_dir, "recording directory")->required();
addJsonFlag(upgrade, upgrade_json);
upgrade->callback([] {
  try {
    const camera::UpgradeResult r = camera::upgradeRecording(upgrade_dir);
    if (upgrade_json) {
      printJson({{"recording", upgrade_dir},
                 {"frames", r.frames},
                 {"from_format", r.from_format},
                 {"format", camera::kRecordingFormat}});
      return;
    }
    std::printf("%s: %lld frames checked, format %d -> %d (frames, index and metadata now carry checksums)\n",
                upgrade_dir.c_str(), static_cast<long long>(r.frames), r.from_format, camera::kRecordingFormat);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "linenav record upgrade: %s\n", e.what());
    exitWith(1);
  }
});
}  // namespace linenav::tools

}  // namespace linenav::tools
