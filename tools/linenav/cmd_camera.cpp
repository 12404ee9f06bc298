// SPDX-License-Identifier: MIT
// `linenav camera ...`: bring-up of a camera by the same address the daemon's config uses.
//   linenav camera info DEVICE                 what the device is and what it negotiated
//   linenav camera grab DEVICE --out f.png     grab frames, save the last, print frames/s;
//                  [--lines]                   with the line segments the daemon would
//                                              extract drawn on it (undistorted first)
//   linenav camera fake-gige [--source URI]    serve a test pattern, or another camera's
//                                              frames (sim:WORLD), as a GigE Vision camera
//   linenav camera calibrate DEVICE|--images DIR --board chessboard:9x6:0.025 --out calib.yaml
//                                              calibrate from board views (OpenCV), write the
//                                              file the cameras, the daemon and import read
#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <thread>

#include "command.hpp"
#include "linenav/core/clock.hpp"
#include "linenav/drivers/camera/calibration.hpp"
#include "linenav/drivers/camera/camera.hpp"
#include "linenav/drivers/camera/chessboard_calibration.hpp"
#include "linenav/drivers/camera/fake_gige.hpp"
#include "linenav/drivers/camera/image_import.hpp"
#include "linenav/drivers/devices/simulated.hpp"
#include "linenav/pipeline/features/features.hpp"
#include "linenav/pipeline/features/undistort.hpp"

namespace linenav::tools {

namespace {

struct CameraArgs {
  std::string device;
  camera::OpenOptions open;
  std::string out;
  int frames = 1;
  double timeout_s = 2.0;
  bool lines = false;
  bool json = false;
};

// The last frame as the extract stage sees it (grey, undistorted when the intrinsics carry
// distortion) with its segments drawn, coloured by orientation as `map show` draws them.
struct LinesDrawn {
  cv::Mat image;
  std::size_t segments = 0;
  double extract_ms = 0.0;
};
LinesDrawn drawLines(const cv::Mat& frame, const core::Intrinsics& K) {
  cv::Mat gray;
  if (frame.channels() == 1) {
    gray = frame;
  } else {
    cv::cvtColor(frame, gray, frame.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  }
  features::Extractor extractor(K);
  const core::Timestamp t0 = core::now();
  const features::Features f = extractor.extract(gray);
  LinesDrawn out;
  out.extract_ms = core::toSeconds(core::now() - t0) * 1e3;
  out.segments = f.size();
  cv::Mat shown = K.hasDistortion() ? features::LensUndistortion(K).apply(gray) : gray;
  cv::cvtColor(shown, out.image, cv::COLOR_GRAY2BGR);
  for (const features::Segment& s : f.segments) {
    const double c = std::abs(std::cos(s.theta));
    const cv::Scalar colour =
        c > 0.8 ? cv::Scalar(0, 0, 255) : (c < 0.3 ? cv::Scalar(0, 200, 0) : cv::Scalar(255, 80, 0));
    cv::line(out.image, s.a, s.b, colour, 2, cv::LINE_AA);
  }
  char label[64];
  std::snprintf(label, sizeof label, "%zu segments (%.1f ms)", out.segments, out.extract_ms);
  cv::putText(out.image, label, {8, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 255, 255), 1, cv::LINE_AA);
  return out;
}

nlohmann::json countersJson(const camera::Camera& cam) {
  const camera::CameraCounters c = cam.counters();
  return {{"completed", c.completed}, {"failed", c.failed}, {"underruns", c.underruns}, {"timeouts", c.timeouts}};
}

void addOpenOptions(CLI::App* cmd, CameraArgs& a) {
  cmd->add_option("DEVICE", a.device, "camera address: aravis:ID-OR-IP, v4l2:/dev/videoN, replay:DIR, sim:WORLD")
      ->required();
  cmd->add_option("--width", a.open.width, "requested width, pixels")->capture_default_str();
  cmd->add_option("--height", a.open.height, "requested height, pixels")->capture_default_str();
  cmd->add_option("--fps", a.open.fps, "requested frame rate")->capture_default_str();
  cmd->add_option("--calibration", a.open.calibration, "OpenCV calibration file (YAML/XML/JSON)");
}

const char* statusName(camera::GrabResult::Status s) {
  switch (s) {
    case camera::GrabResult::Status::Ok:
      return "ok";
    case camera::GrabResult::Status::Timeout:
      return "timeout";
    case camera::GrabResult::Status::End:
      return "end of source";
    case camera::GrabResult::Status::Lost:
      return "lost";
  }
  return "?";
}

void printCounters(const camera::Camera& cam) {
  const camera::CameraCounters c = cam.counters();
  std::printf("  counters: completed %llu, failed %llu, underruns %llu, timeouts %llu\n",
              static_cast<unsigned long long>(c.completed), static_cast<unsigned long long>(c.failed),
              static_cast<unsigned long long>(c.underruns), static_cast<unsigned long long>(c.timeouts));
}

int runInfo(const CameraArgs& a) {
  auto cam = devices::openCamera(a.device, a.open, devices::allDevices());
  cam->start();
  const core::Intrinsics& k = cam->intrinsics();
  if (a.json) {
    cv::Mat frame(k.height, k.width, cam->imageType());
    const camera::GrabResult r = cam->grab(frame, core::fromSeconds(a.timeout_s));
    printJson({{"device", a.device},
               {"description", cam->describe()},
               {"width", k.width},
               {"height", k.height},
               {"intrinsics", k.valid() ? toJson(k) : nlohmann::json(nullptr)},
               {"first_frame", statusName(r.status)},
               {"error", r.error},
               {"counters", countersJson(*cam)}});
    return r.ok() ? 0 : kExitDevice;
  }
  std::printf("%s\n", cam->describe().c_str());
  if (k.valid()) {
    std::printf("  intrinsics: %dx%d fx %.3f fy %.3f cx %.3f cy %.3f, distortion %.5f %.5f %.5f %.5f %.5f\n", k.width,
                k.height, k.fx, k.fy, k.cx, k.cy, k.distortion[0], k.distortion[1], k.distortion[2], k.distortion[3],
                k.distortion[4]);
  } else {
    std::printf("  intrinsics: unknown (%dx%d, no calibration file)\n", k.width, k.height);
  }
  cv::Mat frame(k.height, k.width, cam->imageType());
  const camera::GrabResult r = cam->grab(frame, core::fromSeconds(a.timeout_s));
  std::printf("  first frame: %s%s%s\n", statusName(r.status), r.error.empty() ? "" : ": ", r.error.c_str());
  printCounters(*cam);
  return r.ok() ? 0 : kExitDevice;
}

int runGrab(const CameraArgs& a) {
  if (a.frames < 1) {
    std::fprintf(stderr, "linenav camera grab: --frames %d: must be >= 1\n", a.frames);
    return kExitUsage;
  }
  auto cam = devices::openCamera(a.device, a.open, devices::allDevices());
  cam->start();
  if (!a.json) std::printf("%s\n", cam->describe().c_str());
  const core::Intrinsics& k = cam->intrinsics();
  cv::Mat frame(k.height, k.width, cam->imageType());
  int received = 0;
  int timeouts_in_a_row = 0;
  core::Timestamp first{}, last{};
  int rc = 0;
  while (received < a.frames) {
    const camera::GrabResult r = cam->grab(frame, core::fromSeconds(a.timeout_s));
    if (r.ok()) {
      if (received == 0) first = r.receive_time;
      last = r.receive_time;
      ++received;
      timeouts_in_a_row = 0;
      continue;
    }
    if (r.status == camera::GrabResult::Status::Timeout && ++timeouts_in_a_row < 3) continue;
    std::fprintf(stderr, "linenav camera grab: %s after %d frames%s%s\n", statusName(r.status), received,
                 r.error.empty() ? "" : ": ", r.error.c_str());
    rc = r.status == camera::GrabResult::Status::End && received > 0 ? 0 : kExitDevice;
    break;
  }
  std::optional<LinesDrawn> lines;
  if (a.lines && received > 0) lines = drawLines(frame, k);
  const cv::Mat& saved = lines ? lines->image : frame;
  if (a.json) {
    bool written = false;
    if (received > 0 && !a.out.empty()) {
      written = cv::imwrite(a.out, saved);
      if (!written) {
        std::fprintf(stderr, "linenav camera grab: cannot write %s\n", a.out.c_str());
        rc = rc == 0 ? kExitFailure : rc;
      }
    }
    const double seconds = core::toSeconds(last - first);
    printJson({{"device", a.device},
               {"description", cam->describe()},
               {"received", received},
               {"seconds", received > 1 ? seconds : 0.0},
               {"frames_per_s", received > 1 && seconds > 0.0 ? (received - 1) / seconds : 0.0},
               {"counters", countersJson(*cam)},
               {"segments", lines ? nlohmann::json(lines->segments) : nlohmann::json(nullptr)},
               {"extract_ms", lines ? nlohmann::json(lines->extract_ms) : nlohmann::json(nullptr)},
               {"out", written ? nlohmann::json(a.out) : nlohmann::json(nullptr)}});
    return rc;
  }
  if (received > 1) {
    const double seconds = core::toSeconds(last - first);
    std::printf("received %d frames, %.2f frames/s (%d intervals over %.3f s)\n", received,
                seconds > 0.0 ? (received - 1) / seconds : 0.0, received - 1, seconds);
  } else {
    std::printf("received %d frame%s\n", received, received == 1 ? "" : "s");
  }
  printCounters(*cam);
  if (lines) std::printf("%zu line segments in the last frame (%.1f ms)\n", lines->segments, lines->extract_ms);
  if (received > 0 && !a.out.empty()) {
    if (!cv::imwrite(a.out, saved)) {
      std::fprintf(stderr, "linenav camera grab: cannot write %s\n", a.out.c_str());
      return 1;
    }
    std::printf("wrote %s (%dx%d)\n", a.out.c_str(), frame.cols, frame.rows);
  }
  return rc;
}

volatile std::sig_atomic_t g_stop = 0;

int runFakeGige(camera::FakeGigeOptions options, const std::string& source_uri, double seconds, bool json) {
  camera::FrameSource source;
  std::shared_ptr<std::atomic<std::uint64_t>> misses;
  std::string what = "a moving test pattern";
  if (!source_uri.empty()) {
    // Frames of another camera (sim:WORLD, replay:DIR, ...) re-served over GigE Vision.
    camera::OpenOptions open;
    open.width = options.width;
    open.height = options.height;
    open.fps = options.fps;
    std::shared_ptr<camera::Camera> cam = devices::openCamera(source_uri, open, devices::allDevices());
    cam->start();
    options.width = cam->intrinsics().width;
    options.height = cam->intrinsics().height;
    misses = std::make_shared<std::atomic<std::uint64_t>>(0);
    source = camera::frameSourceFrom(cam, std::chrono::milliseconds(200), misses);
    what = cam->describe();
  } else {
    // A moving diagonal ramp with a bright bar, so a viewer sees motion and a grab can be
    // checked by eye.
    source = [](cv::Mat& f, std::uint64_t id) {
      for (int y = 0; y < f.rows; ++y) {
        auto* row = f.ptr<std::uint8_t>(y);
        for (int x = 0; x < f.cols; ++x) row[x] = static_cast<std::uint8_t>((x + y + static_cast<int>(id)) & 0xff);
      }
      const int bar = static_cast<int>(id * 4 % static_cast<std::uint64_t>(std::max(1, f.cols - 8)));
      f.colRange(bar, bar + 8).setTo(cv::Scalar(255));
    };
  }
  camera::FakeGigeCamera fake(options, source);
  if (json) {
    printJson({{"event", "ready"},
               {"serial", options.serial},
               {"address", options.address},
               {"device", "aravis:" + options.address},
               {"serving", what},
               {"width", options.width},
               {"height", options.height}});
  } else {
    std::printf("fake GigE Vision camera serial %s on %s (open it as aravis:%s) serving %s; %s\n",
                options.serial.c_str(), options.address.c_str(), options.address.c_str(), what.c_str(),
                seconds > 0 ? ("for " + std::to_string(seconds) + " s").c_str() : "Ctrl-C to stop");
    std::fflush(stdout);
  }
  std::signal(SIGINT, [](int) { g_stop = 1; });
  std::signal(SIGTERM, [](int) { g_stop = 1; });
  const core::Timestamp end = core::now() + core::fromSeconds(seconds);
  while (g_stop == 0 && (seconds <= 0 || core::now() < end)) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  if (json) {
    printJson({{"event", "stopped"},
               {"frames_served", fake.framesServed()},
               {"black_frames", misses ? nlohmann::json(misses->load()) : nlohmann::json(nullptr)}});
    return 0;
  }
  std::printf("served %llu frames", static_cast<unsigned long long>(fake.framesServed()));
  if (misses) std::printf(", %llu sent black (source late)", static_cast<unsigned long long>(misses->load()));
  std::printf("\n");
  return 0;
}

struct CalibrateArgs {
  std::string device;
  camera::OpenOptions open;
  std::string images;
  std::string board = "chessboard:9x6:0.025";
  std::string out;
  camera::CalibrationOptions options;
  int views = 20;
  double seconds = 120.0;
};

// A view from a live camera is kept when the board moved since every kept view: its centre
// by a tenth of the image width, or its apparent size by 15 %, or it turned (the corner
// grid's first row by 10 degrees), so the views differ enough to constrain the lens.
struct ViewShape {
  cv::Point2f centre;
  double size = 0.0;
  double angle = 0.0;
};

ViewShape shapeOf(const std::vector<cv::Point2f>& c, const camera::BoardSpec& b) {
  ViewShape s;
  for (const cv::Point2f& p : c) s.centre += p;
  s.centre *= 1.0F / static_cast<float>(c.size());
  const cv::Point2f row = c[static_cast<std::size_t>(b.cols - 1)] - c[0];
  const cv::Point2f col = c[static_cast<std::size_t>((b.rows - 1) * b.cols)] - c[0];
  s.size = std::sqrt(std::abs(static_cast<double>(row.cross(col))));
  s.angle = std::atan2(row.y, row.x);
  return s;
}

bool novel(const ViewShape& v, const std::vector<ViewShape>& kept, int width) {
  for (const ViewShape& k : kept) {
    const bool moved = cv::norm(v.centre - k.centre) > 0.1 * width;
    const bool scaled = std::abs(v.size - k.size) > 0.15 * k.size;
    const bool turned = std::abs(std::remainder(v.angle - k.angle, 2 * CV_PI)) > 10.0 * CV_PI / 180.0;
    if (!moved && !scaled && !turned) return false;
  }
  return true;
}

int runCalibrate(CalibrateArgs a) {
  const camera::BoardSpec board = camera::parseBoard(a.board);
  if (a.device.empty() == a.images.empty()) {
    std::fprintf(stderr, "linenav camera calibrate: give a DEVICE or --images DIR (one of them)\n");
    return 2;
  }
  std::vector<std::vector<cv::Point2f>> views;
  std::vector<std::string> names;
  cv::Size size;
  std::string source;
  if (!a.images.empty()) {
    source = "images:" + a.images;
    const std::vector<std::filesystem::path> files = camera::listImages(a.images);
    if (files.empty()) {
      std::fprintf(stderr, "linenav camera calibrate: %s: no images (.png, .jpg, .jpeg, .pgm)\n", a.images.c_str());
      return 1;
    }
    for (const std::filesystem::path& f : files) {
      const cv::Mat gray = cv::imread(f.string(), cv::IMREAD_GRAYSCALE);
      if (gray.empty()) {
        std::fprintf(stderr, "linenav camera calibrate: %s: cannot be read as an image\n", f.c_str());
        return 1;
      }
      if (size.area() == 0) size = gray.size();
      if (gray.size() != size) {
        std::fprintf(stderr, "linenav camera calibrate: %s: is %dx%d but %s is %dx%d (one camera, one size)\n",
                     f.c_str(), gray.cols, gray.rows, files.front().c_str(), size.width, size.height);
        return 1;
      }
      std::vector<cv::Point2f> corners = camera::findBoard(gray, board);
      std::printf("  %s: %s\n", f.filename().c_str(), corners.empty() ? "no board" : "board found");
      if (!corners.empty()) {
        views.push_back(std::move(corners));
        names.push_back(f.filename().string());
      }
    }
  } else {
    source = a.device;
    auto cam = devices::openCamera(a.device, a.open, devices::allDevices());
    cam->start();
    std::printf("%s\nshow the %s board at different places, distances and angles; %d views wanted\n",
                cam->describe().c_str(), board.text().c_str(), a.views);
    const core::Intrinsics& k = cam->intrinsics();
    size = cv::Size(k.width, k.height);
    cv::Mat frame(k.height, k.width, cam->imageType());
    cv::Mat gray;
    std::vector<ViewShape> kept;
    const core::Timestamp end = core::now() + core::fromSeconds(a.seconds);
    while (static_cast<int>(views.size()) < a.views && core::now() < end) {
      const camera::GrabResult r = cam->grab(frame, core::fromSeconds(2.0));
      if (r.status == camera::GrabResult::Status::Timeout) continue;
      if (!r.ok()) {
        std::printf("camera: %s%s%s; calibrating with the %zu views kept\n", statusName(r.status),
                    r.error.empty() ? "" : ": ", r.error.c_str(), views.size());
        break;
      }
      if (frame.channels() == 1) {
        gray = frame;
      } else {
        cv::cvtColor(frame, gray, cv::COLOR_BGR2GRAY);
      }
      std::vector<cv::Point2f> corners = camera::findBoard(gray, board, /*fast_check=*/true);
      if (corners.empty()) continue;
      const ViewShape shape = shapeOf(corners, board);
      if (!novel(shape, kept, size.width)) continue;
      kept.push_back(shape);
      views.push_back(std::move(corners));
      names.push_back("view " + std::to_string(views.size()));
      std::printf("  view %zu/%d kept (board centre %.0f, %.0f)\n", views.size(), a.views, shape.centre.x,
                  shape.centre.y);
      std::fflush(stdout);
    }
  }
  std::printf("%zu views with the whole board\n", views.size());
  const camera::CalibrationResult result = camera::calibrate(views, size, board, a.options);
  // The worst views first: what to retake when the RMS is refused.
  std::vector<std::size_t> order(views.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](std::size_t x, std::size_t y) { return result.view_rms_px[x] > result.view_rms_px[y]; });
  for (std::size_t i = 0; i < std::min<std::size_t>(3, order.size()); ++i) {
    std::printf("  worst views: %s %.3f px\n", names[order[i]].c_str(), result.view_rms_px[order[i]]);
  }
  const core::Intrinsics& k = result.intrinsics;
  std::printf("RMS reprojection error %.3f px over %zu views (limit %.3f px)\n", result.rms_px, views.size(),
              a.options.max_rms_px);
  std::printf("  %dx%d fx %.3f fy %.3f cx %.3f cy %.3f\n  distortion k1 %.6f k2 %.6f p1 %.6f p2 %.6f k3 %.6f\n",
              k.width, k.height, k.fx, k.fy, k.cx, k.cy, k.distortion[0], k.distortion[1], k.distortion[2],
              k.distortion[3], k.distortion[4]);
  camera::acceptCalibration(result, a.options);
  camera::CalibrationReport report;
  report.rms_px = result.rms_px;
  report.views = static_cast<int>(views.size());
  report.board = board.text();
  report.source = source;
  camera::writeCalibration(a.out, k, report);
  // Read back through the reader every consumer uses, so what was written is what they get.
  const camera::CalibrationFile back = camera::readCalibration(a.out);
  std::printf("wrote %s (distortion %s)\n", a.out.c_str(), camera::describeDistortion(back).c_str());
  return 0;
}

// A camera that cannot be opened (bad address, absent or failing device) ends the command
// with kExitDevice and the driver's message.
int deviceGuarded(const char* what, int (*fn)(const CameraArgs&), const CameraArgs& a) {
  try {
    return fn(a);
  } catch (const camera::CameraError& e) {
    std::fprintf(stderr, "linenav camera %s: %s\n", what, e.what());
    return kExitDevice;
  }
}

}  // namespace

void register_camera(CLI::App& app) {
  CLI::App& group = commandGroup(app, "camera", "Camera bring-up: info, grab, calibrate, a fake GigE Vision camera");

  static CameraArgs info_args;
  CLI::App* info = group.add_subcommand("info", "Open a camera and print what it is and what it negotiated");
  addOpenOptions(info, info_args);
  addJsonFlag(info, info_args.json);
  info->callback([] {
    const int rc = deviceGuarded("info", runInfo, info_args);
    if (rc != 0) exitWith(rc);
  });

  static CameraArgs grab_args;
  CLI::App* grab = group.add_subcommand("grab", "Grab frames, print the frames/s received, save the last one");
  addOpenOptions(grab, grab_args);
  grab->add_option("--out", grab_args.out, "write the last frame here (PNG, lossless)");
  grab->add_option("--frames", grab_args.frames, "frames to grab")->capture_default_str();
  grab->add_option("--timeout", grab_args.timeout_s, "seconds to wait for each frame")->capture_default_str();
  grab->add_flag("--lines", grab_args.lines, "draw the line segments of the last frame on it (undistorted)");
  addJsonFlag(grab, grab_args.json);
  grab->callback([] {
    const int rc = deviceGuarded("grab", runGrab, grab_args);
    if (rc != 0) exitWith(rc);
  });

  static CalibrateArgs cal;
  CLI::App* calibrate = group.add_subcommand(
      "calibrate", "Calibrate a camera from chessboard views (live or a folder of images) and write its calibration");
  calibrate->add_option("DEVICE", cal.device, "camera address (or give --images)");
  calibrate->add_option("--images", cal.images, "folder of board images instead of a camera");
  calibrate->add_option("--board", cal.board, "chessboard:COLSxROWS:SQUARE_M, inner corners and square side")
      ->capture_default_str();
  calibrate->add_option("--out", cal.out, "calibration file to write (OpenCV YAML)")->required();
  calibrate->add_option("--max-rms", cal.options.max_rms_px, "refuse an RMS reprojection error above this, px")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  calibrate->add_option("--min-views", cal.options.min_views, "refuse fewer board views")
      ->capture_default_str()
      ->check(CLI::Range(3, 1000));
  calibrate->add_flag("--fix-k3", cal.options.fix_k3, "keep k3 = 0 (a normal lens, few views)");
  calibrate->add_option("--views", cal.views, "live camera: views to collect")
      ->capture_default_str()
      ->check(CLI::Range(3, 1000));
  calibrate->add_option("--seconds", cal.seconds, "live camera: give up collecting after this long")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  calibrate->add_option("--width", cal.open.width, "live camera: requested width, pixels")->capture_default_str();
  calibrate->add_option("--height", cal.open.height, "live camera: requested height, pixels")->capture_default_str();
  calibrate->add_option("--fps", cal.open.fps, "live camera: requested frame rate")->capture_default_str();
  calibrate->callback([] {
    int rc = 1;
    try {
      rc = runCalibrate(cal);
    } catch (const camera::CameraError& e) {
      std::fprintf(stderr, "linenav camera calibrate: %s\n", e.what());
      rc = kExitDevice;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "linenav camera calibrate: %s\n", e.what());
      rc = 1;
    }
    if (rc != 0) exitWith(rc);
  });

  static camera::FakeGigeOptions fake_options;
  static double fake_seconds = 0.0;
  static std::string fake_source;
  CLI::App* fake =
      group.add_subcommand("fake-gige", "Serve a test pattern or another camera's frames as a GigE Vision camera");
  fake->add_option("--address", fake_options.address, "interface address or name")->capture_default_str();
  fake->add_option("--serial", fake_options.serial, "serial number")->capture_default_str();
  fake->add_option("--width", fake_options.width, "initial width")->capture_default_str();
  fake->add_option("--height", fake_options.height, "initial height")->capture_default_str();
  fake->add_option("--fps", fake_options.fps, "initial frame rate")->capture_default_str();
  fake->add_option("--seconds", fake_seconds, "stop after this long (0 = until Ctrl-C)")->capture_default_str();
  fake->add_option("--source", fake_source, "serve this camera's frames (e.g. sim:WORLD) instead of a test pattern");
  static bool fake_json = false;
  fake->add_flag("--json", fake_json, "one JSON line when serving and one when stopped, instead of text");
  fake->callback([] {
    const int rc = runFakeGige(fake_options, fake_source, fake_seconds, fake_json);
    if (rc != 0) exitWith(rc);
  });
}

}  // namespace linenav::tools
