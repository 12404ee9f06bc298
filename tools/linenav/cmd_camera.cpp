// `linenav camera ...`: bring-up of a camera by the same address the daemon's config uses.
//   linenav camera info DEVICE                 what the device is and what it negotiated
//   linenav camera grab DEVICE --out f.png     grab frames, save the last, print frames/s
//   linenav camera fake-gige [--source URI]    serve a test pattern, or another camera's
//                                              frames (sim:WORLD), as a GigE Vision camera
#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <csignal>
#include <cstdio>
#include <thread>

#include "command.hpp"
#include "linenav/core/clock.hpp"
#include "linenav/drivers/camera/camera.hpp"
#include "linenav/drivers/camera/fake_gige.hpp"
#include "linenav/drivers/devices/simulated.hpp"

namespace linenav::tools {

namespace {

struct CameraArgs {
  std::string device;
  camera::OpenOptions open;
  std::string out;
  int frames = 1;
  double timeout_s = 2.0;
};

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
  std::printf("%s\n", cam->describe().c_str());
  const core::Intrinsics& k = cam->intrinsics();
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
  return r.ok() ? 0 : 3;
}

int runGrab(const CameraArgs& a) {
  if (a.frames < 1) {
    std::fprintf(stderr, "linenav camera grab: --frames %d: must be >= 1\n", a.frames);
    return 2;
  }
  auto cam = devices::openCamera(a.device, a.open, devices::allDevices());
  cam->start();
  std::printf("%s\n", cam->describe().c_str());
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
    rc = r.status == camera::GrabResult::Status::End && received > 0 ? 0 : 3;
    break;
  }
  if (received > 1) {
    const double seconds = core::toSeconds(last - first);
    std::printf("received %d frames, %.2f frames/s (%d intervals over %.3f s)\n", received,
                seconds > 0.0 ? (received - 1) / seconds : 0.0, received - 1, seconds);
  } else {
    std::printf("received %d frame%s\n", received, received == 1 ? "" : "s");
  }
  printCounters(*cam);
  if (received > 0 && !a.out.empty()) {
    if (!cv::imwrite(a.out, frame)) {
      std::fprintf(stderr, "linenav camera grab: cannot write %s\n", a.out.c_str());
      return 1;
    }
    std::printf("wrote %s (%dx%d)\n", a.out.c_str(), frame.cols, frame.rows);
  }
  return rc;
}

volatile std::sig_atomic_t g_stop = 0;

int runFakeGige(camera::FakeGigeOptions options, const std::string& source_uri, double seconds) {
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
  std::printf("fake GigE Vision camera serial %s on %s (open it as aravis:%s) serving %s; %s\n", options.serial.c_str(),
              options.address.c_str(), options.address.c_str(), what.c_str(),
              seconds > 0 ? ("for " + std::to_string(seconds) + " s").c_str() : "Ctrl-C to stop");
  std::fflush(stdout);
  std::signal(SIGINT, [](int) { g_stop = 1; });
  std::signal(SIGTERM, [](int) { g_stop = 1; });
  const core::Timestamp end = core::now() + core::fromSeconds(seconds);
  while (g_stop == 0 && (seconds <= 0 || core::now() < end)) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  std::printf("served %llu frames", static_cast<unsigned long long>(fake.framesServed()));
  if (misses) std::printf(", %llu sent black (source late)", static_cast<unsigned long long>(misses->load()));
  std::printf("\n");
  return 0;
}

}  // namespace

void register_camera(CLI::App& app) {
  CLI::App& group = commandGroup(app, "camera", "Camera bring-up: info, grab, a fake GigE Vision camera");

  static CameraArgs info_args;
  CLI::App* info = group.add_subcommand("info", "Open a camera and print what it is and what it negotiated");
  addOpenOptions(info, info_args);
  info->callback([] {
    const int rc = runInfo(info_args);
    if (rc != 0) exitWith(rc);
  });

  static CameraArgs grab_args;
  CLI::App* grab = group.add_subcommand("grab", "Grab frames, print the frames/s received, save the last one");
  addOpenOptions(grab, grab_args);
  grab->add_option("--out", grab_args.out, "write the last frame here (PNG, lossless)");
  grab->add_option("--frames", grab_args.frames, "frames to grab")->capture_default_str();
  grab->add_option("--timeout", grab_args.timeout_s, "seconds to wait for each frame")->capture_default_str();
  grab->callback([] {
    const int rc = runGrab(grab_args);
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
  fake->callback([] {
    const int rc = runFakeGige(fake_options, fake_source, fake_seconds);
    if (rc != 0) exitWith(rc);
  });
}

}  // namespace linenav::tools
