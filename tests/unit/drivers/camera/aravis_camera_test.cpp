// SPDX-License-Identifier: MIT
// AravisCamera against Aravis's own fake GigE Vision camera on 127.0.0.1, in this process:
// pixel-exact frames, the delivered frame rate, Bayer conversion, ROI / exposure / gain,
// timestamps, loss within 1 s of the camera stopping and reconnection, bad addresses.
#include "linenav/drivers/camera/aravis_camera.hpp"

#include <arv.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <regex>
#include <thread>

#include "linenav/drivers/camera/fake_gige.hpp"

namespace linenav::camera {
namespace {

using namespace std::chrono_literals;

bool waitForFreePort() {
  const auto until = std::chrono::steady_clock::now() + 20s;
  while (!gvcpPortFree("127.0.0.1")) {
    if (std::chrono::steady_clock::now() > until) return false;
    std::this_thread::sleep_for(100ms);
  }
  return true;
}

// Known content per frame: pixel (x, y) of frame `id` is (x + 3 y + 7 id) mod 256. Drawn
// with a lookup table over a fixed base image (OpenCV's optimised LUT), so the fake
// camera's thread spends well under a millisecond per frame even in sanitizer builds.
cv::Mat patternBase(int w, int h) {
  cv::Mat base(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) base.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>((x + 3 * y) & 0xff);
  }
  return base;
}
void drawPatternInto(const cv::Mat& base, cv::Mat& frame, std::uint64_t id) {
  cv::Mat lut(1, 256, CV_8UC1);
  for (int v = 0; v < 256; ++v)
    lut.at<std::uint8_t>(v) = static_cast<std::uint8_t>((v + 7 * static_cast<int>(id % 256)) & 0xff);
  cv::LUT(base, lut, frame);
}
// For the fake camera's thread: its own base, built once per size.
void drawPattern(cv::Mat& frame, std::uint64_t id) {
  thread_local cv::Mat base;
  if (base.cols != frame.cols || base.rows != frame.rows) base = patternBase(frame.cols, frame.rows);
  drawPatternInto(base, frame, id);
}
cv::Mat expectedPattern(int w, int h, std::uint64_t id) {
  cv::Mat m(h, w, CV_8UC1);
  drawPatternInto(patternBase(w, h), m, id);
  // Spot-check the table against the definition so the test cannot agree with itself.
  EXPECT_EQ(m.at<std::uint8_t>(h - 1, w - 1), static_cast<std::uint8_t>((w - 1 + 3 * (h - 1) + 7 * (id % 256)) & 0xff));
  return m;
}

AravisConfig loopback() {
  AravisConfig c;
  c.address = "127.0.0.1";
  return c;
}

class AravisFake : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(waitForFreePort()) << "127.0.0.1:3956 stayed busy";
    fake_ = std::make_unique<FakeGigeCamera>(FakeGigeOptions{}, drawPattern);
  }
  std::unique_ptr<FakeGigeCamera> fake_;
};

TEST_F(AravisFake, FramesArePixelExact) {
  AravisCamera camera(loopback());
  EXPECT_EQ(camera.settings().width, 640);
  EXPECT_EQ(camera.settings().height, 480);
  EXPECT_EQ(camera.settings().pixel_format, "Mono8");
  cv::Mat out(480, 640, CV_8UC1);
  const std::uint8_t* before = out.data;
  for (int i = 0; i < 10; ++i) {
    const GrabResult r = camera.grab(out, 2s);
    ASSERT_TRUE(r.ok()) << r.error;
    EXPECT_EQ(out.data, before) << "grab reallocated the caller's buffer";
    const cv::Mat diff = out != expectedPattern(640, 480, r.sequence);
    EXPECT_EQ(cv::countNonZero(diff), 0) << "frame " << r.sequence;
  }
}

TEST_F(AravisFake, OpensByDiscoveredDeviceId) {
  AravisConfig config;
  config.address = "Aravis-Fake-LINENAV01";  // vendor-model-serial as discovery lists it
  AravisCamera camera(config);
  EXPECT_EQ(camera.settings().serial, "LINENAV01");
  cv::Mat out(480, 640, CV_8UC1);
  const GrabResult r = camera.grab(out, 2s);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(cv::countNonZero(out != expectedPattern(640, 480, r.sequence)), 0);
}

TEST_F(AravisFake, Delivers30FramesPerSecondAt640x480) {
  AravisConfig config = loopback();
  config.fps = 30.0;
  AravisCamera camera(config);
  // The rate the driver set, read back from the camera's AcquisitionFrameRate feature.
  EXPECT_NEAR(camera.settings().fps, 30.0, 0.01);
  cv::Mat out(480, 640, CV_8UC1);
  GrabResult r = camera.grab(out, 2s);  // stream running
  ASSERT_TRUE(r.ok()) << r.error;
  // 75 frame intervals (2.5 s at 30 fps), timed twice over the same frames: by the camera's
  // own timestamps (when the fake produced each frame) and by when each was complete on the
  // host. The fake camera is a thread on this host, so a loaded machine slows it down; what
  // the driver owns is that the host receives frames at the rate the camera produces them,
  // neither lagging behind nor draining a backlog in a burst.
  const core::Timestamp first_capture = r.capture_time;
  const core::Timestamp first_receive = r.receive_time;
  std::uint64_t gaps = 0;
  std::uint64_t last = r.sequence;
  constexpr int kIntervals = 75;
  for (int i = 0; i < kIntervals; ++i) {
    r = camera.grab(out, 1s);
    ASSERT_TRUE(r.ok()) << r.error;
    if (r.sequence != last + 1) gaps += r.sequence - last - 1;
    last = r.sequence;
  }
  const double produced_fps = kIntervals / core::toSeconds(r.capture_time - first_capture);
  const double received_fps = kIntervals / core::toSeconds(r.receive_time - first_receive);
  const AravisCounters c = camera.aravisCounters();
  std::printf(
      "[ measured ] aravis 640x480 @30: %d frame intervals; camera produced %.2f frames/s, host received "
      "%.2f frames/s; missing ids %llu, completed %llu failed %llu underruns %llu\n",
      kIntervals, produced_fps, received_fps, static_cast<unsigned long long>(gaps),
      static_cast<unsigned long long>(c.completed), static_cast<unsigned long long>(c.failed),
      static_cast<unsigned long long>(c.underruns));
  EXPECT_LE(produced_fps, 31.5);  // the camera runs at the rate set, not faster
  EXPECT_GE(produced_fps, 10.0);  // and streams at all (a loaded host slows the fake down)
  EXPECT_NEAR(received_fps / produced_fps, 1.0, 0.05);
  EXPECT_GE(c.completed, static_cast<std::uint64_t>(kIntervals + 1));
}

TEST_F(AravisFake, TimestampsMapCameraClockOntoSteadyClock) {
  AravisCamera camera(loopback());
  cv::Mat out(480, 640, CV_8UC1);
  core::Timestamp prev{};
  std::vector<double> periods;
  for (int i = 0; i < 12; ++i) {
    const GrabResult r = camera.grab(out, 2s);
    ASSERT_TRUE(r.ok()) << r.error;
    const core::Timestamp t = core::now();
    EXPECT_LE(r.capture_time, r.receive_time);
    EXPECT_LE(r.receive_time, t);
    EXPECT_LT(t - r.receive_time, 200ms);
    EXPECT_LT(r.receive_time - r.capture_time, 100ms);
    if (i > 0) {
      EXPECT_GT(r.capture_time, prev);
      periods.push_back(core::toSeconds(r.capture_time - prev));
    }
    prev = r.capture_time;
  }
  double mean = 0.0;
  for (double p : periods) mean += p;
  mean /= static_cast<double>(periods.size());
  std::printf("[ measured ] mean capture period %.4f s (camera at 30 fps)\n", mean);
  // The camera's clock mapped onto ours must not compress its frame spacing. A loaded host
  // makes the fake camera late or drop a frame (a longer period, 0.040 s seen in CI), which
  // says nothing about the mapping, so only the lower side is bounded here; the rate itself
  // is checked by Delivers30FramesPerSecondAt640x480.
  EXPECT_GE(mean, 1.0 / 30.0 - 0.004);
  EXPECT_LT(mean, 0.2);
}

TEST_F(AravisFake, RegionExposureAndGainAreApplied) {
  AravisConfig config = loopback();
  config.width = 320;
  config.height = 240;
  config.offset_x = 16;
  config.offset_y = 8;
  config.exposure_us = 5000.0;
  config.gain_db = 2.0;
  config.fps = 20.0;
  AravisCamera camera(config);
  const auto& s = camera.settings();
  EXPECT_EQ(s.width, 320);
  EXPECT_EQ(s.height, 240);
  EXPECT_EQ(s.x, 16);
  EXPECT_EQ(s.y, 8);
  EXPECT_NEAR(s.exposure_us, 5000.0, 1.0);
  EXPECT_FALSE(s.exposure_auto);
  EXPECT_NEAR(s.gain_db, 2.0, 0.5);
  EXPECT_FALSE(s.gain_auto);
  EXPECT_NEAR(s.fps, 20.0, 0.1);
  EXPECT_GT(s.packet_size, 0);
  EXPECT_EQ(s.socket_buffer_bytes, config.socket_buffer_bytes);
  cv::Mat out(240, 320, CV_8UC1);
  const GrabResult r = camera.grab(out, 2s);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(cv::countNonZero(out != expectedPattern(320, 240, r.sequence)), 0);
  EXPECT_NE(camera.describe().find("320x240+16+8"), std::string::npos) << camera.describe();
}

TEST_F(AravisFake, AutoExposureAndGainWhenNotFixed) {
  AravisCamera camera(loopback());
  EXPECT_TRUE(camera.settings().gain_auto);  // the fake camera has GainAuto but no ExposureAuto
  EXPECT_FALSE(camera.settings().exposure_auto);
}

TEST_F(AravisFake, LossIsReportedWithinOneSecondAndTheCameraIsReacquired) {
  AravisCamera camera(loopback());
  cv::Mat out(480, 640, CV_8UC1);
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(camera.grab(out, 2s).ok());

  fake_.reset();  // the camera dies mid-stream
  const auto stopped = core::now();
  GrabResult r;
  while (core::now() - stopped < 3s) {
    r = camera.grab(out, 100ms);
    if (r.status == GrabResult::Status::Lost) break;
  }
  const double after = core::toSeconds(core::now() - stopped);
  std::printf("[ measured ] loss reported %.3f s after the camera stopped: %s\n", after, r.error.c_str());
  ASSERT_EQ(r.status, GrabResult::Status::Lost);
  EXPECT_LE(after, 1.0);
  EXPECT_FALSE(r.error.empty());
  EXPECT_EQ(camera.aravisCounters().losses, 1U);

  // While it is away, grabs keep saying Lost (the robot stays stopped), each within its
  // timeout although every reopening attempt blocks for seconds.
  for (int i = 0; i < 3; ++i) {
    const auto before = core::now();
    EXPECT_EQ(camera.grab(out, 200ms).status, GrabResult::Status::Lost);
    EXPECT_LT(core::now() - before, 400ms);
  }

  // A failed reopening attempt shows up in the reason.
  bool attempt_reported = false;
  const auto away = core::now();
  while (!attempt_reported && core::now() - away < 8s) {
    r = camera.grab(out, 200ms);
    ASSERT_EQ(r.status, GrabResult::Status::Lost);
    attempt_reported = r.error.find("reconnecting:") != std::string::npos;
  }
  std::printf("[ measured ] while away: %s\n", r.error.c_str());
  EXPECT_TRUE(attempt_reported);

  // It comes back: a later grab reconnects and frames are exact again.
  ASSERT_TRUE(waitForFreePort());
  fake_ = std::make_unique<FakeGigeCamera>(FakeGigeOptions{}, drawPattern);
  const auto back = core::now();
  bool ok = false;
  while (core::now() - back < 20s) {
    r = camera.grab(out, 500ms);
    if (r.ok()) {
      ok = true;
      break;
    }
  }
  std::printf("[ measured ] reacquired %.3f s after the camera returned\n", core::toSeconds(core::now() - back));
  ASSERT_TRUE(ok) << r.error;
  EXPECT_EQ(cv::countNonZero(out != expectedPattern(640, 480, r.sequence)), 0);
  EXPECT_EQ(camera.aravisCounters().reconnects, 1U);
}

TEST_F(AravisFake, UndistortsWithTheCalibrationFile) {
  const auto path =
      std::filesystem::temp_directory_path() / ("linenav-aravis-calib-" + std::to_string(::getpid()) + ".yaml");
  core::Intrinsics k;
  k.fx = 400.0;
  k.fy = 401.0;
  k.cx = 320.0;
  k.cy = 240.0;
  k.distortion = {-0.25, 0.05, 0.0, 0.0, 0.0};
  {
    cv::FileStorage out(path.string(), cv::FileStorage::WRITE);
    out << "image_width" << 640 << "image_height" << 480;
    out << "camera_matrix" << cv::Mat(cameraMatrix(k));
    out << "distortion_coefficients" << cv::Mat(cv::Matx<double, 5, 1>(-0.25, 0.05, 0.0, 0.0, 0.0));
  }
  AravisConfig config = parseAravisUri("aravis:127.0.0.1?undistort=true&calibration=" + path.string());
  AravisCamera camera(config);
  std::filesystem::remove(path);
  EXPECT_FALSE(camera.intrinsics().hasDistortion());
  EXPECT_DOUBLE_EQ(camera.intrinsics().fx, 400.0);
  cv::Mat out(480, 640, CV_8UC1);
  const std::uint8_t* buffer = out.data;
  const GrabResult r = camera.grab(out, 2s);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(out.data, buffer);
  k.width = 640;
  k.height = 480;
  cv::Mat expected;
  Undistorter(k).apply(expectedPattern(640, 480, r.sequence), expected);
  EXPECT_EQ(cv::countNonZero(out != expected), 0);
  EXPECT_GT(cv::countNonZero(out != expectedPattern(640, 480, r.sequence)), 10000);  // it did change the image
}

TEST_F(AravisFake, CalibrationForAnotherSizeIsRefused) {
  const auto path =
      std::filesystem::temp_directory_path() / ("linenav-aravis-calib2-" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(path) << "%YAML:1.0\nimage_width: 1280\nimage_height: 960\n"
                         "camera_matrix: [800, 0, 640, 0, 800, 480, 0, 0, 1]\n";
  AravisConfig config = loopback();
  config.calibration = path.string();
  try {
    AravisCamera camera(config);
    FAIL() << "accepted a calibration for another image size";
  } catch (const CameraError& e) {
    EXPECT_NE(std::string(e.what()).find("calibrated for 1280x960 but the camera delivers 640x480"), std::string::npos)
        << e.what();
  }
  config.calibration = path.string() + ".missing";
  try {
    AravisCamera camera(config);
    FAIL() << "accepted a missing calibration file";
  } catch (const CameraError& e) {
    EXPECT_NE(std::string(e.what()).find(config.calibration + ": cannot open calibration file"), std::string::npos)
        << e.what();
  }
  std::filesystem::remove(path);
}

TEST(AravisBayer, BayerFramesAreConvertedToGrayWithTheRightPattern) {
  ASSERT_TRUE(waitForFreePort());
  // A fake camera whose description offers no Mono8, so the driver must take Bayer RG8.
  ArvFakeCamera* probe = arv_fake_camera_new("probe");
  size_t size = 0;
  const char* xml = arv_fake_camera_get_genicam_xml(probe, &size);
  std::string text(xml, size);
  g_object_unref(probe);
  const std::regex mono8(R"(<EnumEntry Name="Mono8"[\s\S]*?</EnumEntry>)");
  ASSERT_TRUE(std::regex_search(text, mono8));
  text = std::regex_replace(text, mono8, "");
  const auto path =
      std::filesystem::temp_directory_path() / ("linenav-fake-bayer-" + std::to_string(::getpid()) + ".xml");
  std::ofstream(path) << text;

  // Colour scene in the RG pattern: R = 200 at (even, even), G = 100, B = 0 at (odd, odd).
  FakeGigeOptions options;
  options.genicam_file = path.string();
  FakeGigeCamera fake(options, [](cv::Mat& frame, std::uint64_t) {
    for (int y = 0; y < frame.rows; ++y) {
      for (int x = 0; x < frame.cols; ++x) {
        const bool ey = y % 2 == 0, ex = x % 2 == 0;
        frame.at<std::uint8_t>(y, x) = (ey && ex) ? 200 : (!ey && !ex) ? 0 : 100;
      }
    }
  });
  AravisCamera camera(loopback());
  EXPECT_EQ(camera.settings().pixel_format, "BayerRG8");
  cv::Mat out(480, 640, CV_8UC1);
  const GrabResult r = camera.grab(out, 2s);
  std::filesystem::remove(path);
  ASSERT_TRUE(r.ok()) << r.error;
  // Gray of (R, G, B) = (200, 100, 0) is 0.299*200 + 0.587*100 = 118.5; swapping R and B
  // (a wrong pattern) would give 81.5.
  const cv::Mat inner = out(cv::Rect(8, 8, 624, 464));
  double lo = 0.0, hi = 0.0;
  cv::minMaxLoc(inner, &lo, &hi);
  EXPECT_GE(lo, 116.0);
  EXPECT_LE(hi, 121.0);
}

TEST(AravisErrors, UnknownCameraIdNamesTheId) {
  AravisConfig config;
  config.address = "Nonexistent-Camera-4242";
  try {
    AravisCamera camera(config);
    FAIL() << "opened a camera that does not exist";
  } catch (const CameraError& e) {
    std::printf("[ message  ] %s\n", e.what());
    EXPECT_NE(std::string(e.what()).find("Nonexistent-Camera-4242"), std::string::npos) << e.what();
  }
}

TEST(AravisUri, OptionsAreParsed) {
  OpenOptions o;
  o.width = 800;
  o.height = 600;
  o.fps = 15;
  const AravisConfig c = parseAravisUri(
      "aravis:192.168.1.10?exposure_us=8000&gain_db=auto&packet_size=8192&buffers=12&lost_after_s=0.75&offset_x=4", o);
  EXPECT_EQ(c.address, "192.168.1.10");
  EXPECT_EQ(c.width, 800);
  EXPECT_EQ(c.height, 600);
  EXPECT_DOUBLE_EQ(c.fps, 15.0);
  ASSERT_TRUE(c.exposure_us.has_value());
  EXPECT_DOUBLE_EQ(*c.exposure_us, 8000.0);
  EXPECT_FALSE(c.gain_db.has_value());
  EXPECT_EQ(c.packet_size, 8192);
  EXPECT_EQ(c.buffers, 12);
  EXPECT_EQ(c.offset_x, 4);
  EXPECT_FALSE(c.offset_y.has_value());
  EXPECT_NEAR(core::toSeconds(c.lost_after), 0.75, 1e-9);
}

TEST(AravisUri, BadOptionsNameTheKeyAndValue) {
  const auto message = [](const std::string& uri) {
    try {
      (void)parseAravisUri(uri);
    } catch (const CameraError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("aravis:cam?exposre_us=10").find("exposre_us = 10: unknown option"), std::string::npos);
  EXPECT_NE(message("aravis:cam?buffers=1").find("buffers = 1: must be in [2, 256]"), std::string::npos);
  EXPECT_NE(message("aravis:cam?gain_db=loud").find("gain_db = loud: expected a number"), std::string::npos);
  EXPECT_NE(message("aravis:cam?lost_after_s=0.02").find("at least two frame periods"), std::string::npos);
  EXPECT_NE(message("aravis:cam?undistort=true").find("needs a calibration file"), std::string::npos);
  EXPECT_NE(message("aravis:").find("expected aravis:ID-OR-IP"), std::string::npos);
  EXPECT_NE(message("aravis:cam?width").find("expected key=value"), std::string::npos);
}

}  // namespace
}  // namespace linenav::camera
