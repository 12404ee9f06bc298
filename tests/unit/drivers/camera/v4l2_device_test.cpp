// SPDX-License-Identifier: MIT
// Grabbing from the first V4L2 device found when the build was configured.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "linenav/drivers/camera/v4l2_camera.hpp"

namespace linenav::camera {
namespace {

using namespace std::chrono_literals;

TEST(V4l2Device, GrabsGrayFramesWithMonotonicTimestamps) {
  V4l2Config c;
  c.device = LINENAV_V4L2_DEVICE;
  V4l2Camera camera(c);
  std::printf("[ device   ] %s\n", camera.describe().c_str());
  cv::Mat out(camera.intrinsics().height, camera.intrinsics().width, CV_8UC1);
  const std::uint8_t* buffer = out.data;
  core::Timestamp prev{};
  int ok = 0;
  const auto start = core::now();
  for (int i = 0; i < 30; ++i) {
    const GrabResult r = camera.grab(out, 2s);
    ASSERT_TRUE(r.ok()) << r.error;
    EXPECT_EQ(out.data, buffer);
    EXPECT_LE(r.capture_time, r.receive_time);
    if (ok > 0) EXPECT_GT(r.capture_time, prev);
    prev = r.capture_time;
    ++ok;
  }
  std::printf("[ measured ] %d frames in %.2f s\n", ok, core::toSeconds(core::now() - start));
  EXPECT_EQ(camera.counters().completed, 30U);
}

}  // namespace
}  // namespace linenav::camera
