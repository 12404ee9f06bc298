// SPDX-License-Identifier: MIT
// The in-process fake GigE Vision camera: a frame source reaches a GigE Vision client
// (AravisCamera) pixel for pixel, and the port guard refuses a second device.
#include "linenav/drivers/camera/fake_gige.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "linenav/drivers/camera/aravis_camera.hpp"

namespace linenav::camera {
namespace {

// Other processes on the machine may briefly hold 127.0.0.1:3956; wait for it.
bool waitForFreePort() {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!gvcpPortFree("127.0.0.1")) {
    if (std::chrono::steady_clock::now() > until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return true;
}

TEST(FakeGige, FrameSourceContentArrivesThroughGigEVision) {
  ASSERT_TRUE(waitForFreePort());
  // A source that draws a moving bar: what a renderer would do, written into the buffer.
  FakeGigeCamera fake({}, [](cv::Mat& frame, std::uint64_t id) {
    frame.setTo(cv::Scalar(17));
    const int x = static_cast<int>(id % static_cast<std::uint64_t>(frame.cols - 10));
    frame.colRange(x, x + 10).setTo(cv::Scalar(240));
  });
  AravisConfig config;
  config.address = "127.0.0.1";
  AravisCamera camera(config);
  cv::Mat out(480, 640, CV_8UC1);
  int checked = 0;
  for (int i = 0; i < 5; ++i) {
    const GrabResult r = camera.grab(out, std::chrono::seconds(2));
    ASSERT_TRUE(r.ok()) << r.error;
    const int x = static_cast<int>(r.sequence % 630);
    EXPECT_EQ(cv::countNonZero(out.colRange(x, x + 10) != 240), 0) << "frame " << r.sequence;
    EXPECT_EQ(cv::countNonZero(out == 240), 10 * 480) << "frame " << r.sequence;
    ++checked;
  }
  EXPECT_EQ(checked, 5);
  EXPECT_GE(fake.framesServed(), 5U);
}

// Stands in for the simulated camera: frame k is a uniform image of value k % 200 + 20
// with the frame number written in its first row.
class CountingCamera final : public Camera {
 public:
  GrabResult grab(cv::Mat& out, core::Duration) override {
    if (out.rows != 480 || out.cols != 640 || out.type() != CV_8UC1) out.create(480, 640, CV_8UC1);
    ++n_;
    out.setTo(cv::Scalar(static_cast<double>(n_ % 200 + 20)));
    out.at<std::uint8_t>(0, 0) = static_cast<std::uint8_t>(n_ & 0xff);
    out.at<std::uint8_t>(0, 1) = static_cast<std::uint8_t>((n_ >> 8) & 0xff);
    GrabResult r;
    r.status = GrabResult::Status::Ok;
    r.sequence = n_;
    r.capture_time = r.receive_time = core::now();
    return r;
  }
  const core::Intrinsics& intrinsics() const override { return k_; }
  std::string describe() const override { return "counting camera"; }

 private:
  core::Intrinsics k_{};
  std::uint64_t n_ = 0;
};

TEST(FakeGige, AnotherCamerasFramesAreServedUnchanged) {
  ASSERT_TRUE(waitForFreePort());
  auto misses = std::make_shared<std::atomic<std::uint64_t>>(0);
  FakeGigeCamera fake({}, frameSourceFrom(std::make_shared<CountingCamera>(), std::chrono::milliseconds(100), misses));
  AravisConfig config;
  config.address = "127.0.0.1";
  AravisCamera camera(config);
  cv::Mat out(480, 640, CV_8UC1);
  std::uint64_t previous = 0;
  for (int i = 0; i < 5; ++i) {
    const GrabResult r = camera.grab(out, std::chrono::seconds(2));
    ASSERT_TRUE(r.ok()) << r.error;
    const std::uint64_t n = out.at<std::uint8_t>(0, 0) | (static_cast<std::uint64_t>(out.at<std::uint8_t>(0, 1)) << 8);
    EXPECT_GT(n, previous);
    previous = n;
    const cv::Mat body = out.rowRange(1, 480);
    EXPECT_EQ(cv::countNonZero(body != static_cast<double>(n % 200 + 20)), 0) << "source frame " << n;
  }
  EXPECT_EQ(misses->load(), 0U);
}

TEST(FakeGige, SecondDeviceOnTheSamePortIsRefused) {
  ASSERT_TRUE(waitForFreePort());
  FakeGigeCamera first({}, [](cv::Mat& f, std::uint64_t) { f.setTo(cv::Scalar(1)); });
  EXPECT_FALSE(gvcpPortFree("127.0.0.1"));
  try {
    FakeGigeCamera second({}, [](cv::Mat& f, std::uint64_t) { f.setTo(cv::Scalar(2)); });
    FAIL() << "a second fake camera on 127.0.0.1 was accepted";
  } catch (const CameraError& e) {
    EXPECT_NE(std::string(e.what()).find("3956"), std::string::npos) << e.what();
  }
}

TEST(FakeGige, UnknownInterfaceIsAnError) {
  try {
    FakeGigeOptions options;
    options.address = "no-such-interface0";
    FakeGigeCamera fake(options, [](cv::Mat& f, std::uint64_t) { f.setTo(cv::Scalar(0)); });
    FAIL() << "fake camera started on a missing interface";
  } catch (const CameraError& e) {
    EXPECT_NE(std::string(e.what()).find("no-such-interface0"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace linenav::camera
