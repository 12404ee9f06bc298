// `linenav record import --images DIR --intrinsics FILE --out RECORDING [--rate HZ]
// [--poses DIR]`: an outside image sequence as a recording (drivers/camera/image_import.hpp),
// ready for `linenav map build` and `linenav localize`.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <optional>
#include <string>

#include "command.hpp"
#include "linenav/drivers/camera/image_import.hpp"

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
                   "calibration: OpenCV YAML/XML, or JSON with CameraMatrix and DistortionCoefficients")
      ->required();
  import->add_option("--out", out, "recording directory to create (must not exist)")->required();
  import->add_option("--rate", options.rate_hz, "frame rate the images were taken at, Hz")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  import->add_option("--poses", poses,
                     "folder of 4x4 camera-to-world matrices (text), paired with the images by frame number");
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
    const camera::ImportResult r = camera::importImages(options);
    if (progress) progress->finish();
    const core::Intrinsics& K = r.intrinsics;
    if (json) {
      printJson({{"images", images},
                 {"recording", out},
                 {"frames", r.frames},
                 {"intrinsics", toJson(K)},
                 {"distortion_kept", K.hasDistortion()},
                 {"poses", r.poses},
                 {"rate_hz", options.rate_hz}});
      return;
    }
    std::printf("%lld frames (%dx%d) from %s -> %s\n", static_cast<long long>(r.frames), K.width, K.height,
                images.c_str(), out.c_str());
    std::printf("  intrinsics fx %.2f fy %.2f cx %.2f cy %.2f, distortion %s\n", K.fx, K.fy, K.cx, K.cy,
                K.hasDistortion() ? "kept (the extractor undistorts)" : "none");
    std::printf("  %s, %.3g Hz\n", r.poses ? "reference poses stored (poses.csv, ground-truth columns)" : "no poses",
                options.rate_hz);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "linenav record import: %s\n", e.what());
    exitWith(1);
  }
});
}  // namespace linenav::tools

}  // namespace linenav::tools
