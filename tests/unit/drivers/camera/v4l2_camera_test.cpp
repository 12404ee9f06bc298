// SPDX-License-Identifier: MIT
// V4L2 camera configuration and error paths (these run everywhere; grabbing from a real
// device is v4l2_device_test.cpp, registered only where /dev/video* exists).
#include "linenav/drivers/camera/v4l2_camera.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "linenav/drivers/camera/camera.hpp"

namespace linenav::camera {
namespace {

std::string openError(const std::string& uri, const OpenOptions& options = {}) {
  try {
    (void)openCamera(uri, options);
  } catch (const CameraError& e) {
    return e.what();
  }
  return "no error";
}

TEST(V4l2Uri, TakesSizeAndRateFromOpenOptionsAndOverridesFromTheAddress) {
  OpenOptions o;
  o.width = 1280;
  o.height = 720;
  o.fps = 15.0;
  o.calibration = "conf/cam.yaml";
  V4l2Config c = parseV4l2Uri("v4l2:/dev/video2", o);
  EXPECT_EQ(c.device, "/dev/video2");
  EXPECT_EQ(c.width, 1280);
  EXPECT_EQ(c.height, 720);
  EXPECT_DOUBLE_EQ(c.fps, 15.0);
  EXPECT_EQ(c.calibration, "conf/cam.yaml");
  EXPECT_TRUE(c.fourcc.empty());
  EXPECT_FALSE(c.exposure_100us.has_value());

  c = parseV4l2Uri("v4l2:/dev/video0?width=320&height=240&fps=60&fourcc=MJPG&buffers=6&exposure_100us=150&undistort=1",
                   o);
  EXPECT_EQ(c.width, 320);
  EXPECT_EQ(c.height, 240);
  EXPECT_DOUBLE_EQ(c.fps, 60.0);
  EXPECT_EQ(c.fourcc, "MJPG");
  EXPECT_EQ(c.buffers, 6);
  ASSERT_TRUE(c.exposure_100us.has_value());
  EXPECT_EQ(*c.exposure_100us, 150);
  EXPECT_TRUE(c.undistort);

  c = parseV4l2Uri("v4l2:/dev/video0?exposure_100us=auto");
  EXPECT_FALSE(c.exposure_100us.has_value());
}

TEST(V4l2Uri, BadAddressesAreClearErrors) {
  const auto message = [](const std::string& uri) {
    try {
      (void)parseV4l2Uri(uri);
    } catch (const CameraError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("v4l2:video0").find("expected v4l2:/dev/videoN"), std::string::npos);
  EXPECT_NE(message("v4l2:").find("expected v4l2:/dev/videoN"), std::string::npos);
  EXPECT_NE(message("v4l2:/dev/video0?fourcc=H264").find("fourcc = H264: expected GREY, YUYV, UYVY or MJPG"),
            std::string::npos);
  EXPECT_NE(message("v4l2:/dev/video0?fps=0").find("fps = 0: must be in"), std::string::npos);
  EXPECT_NE(message("v4l2:/dev/video0?widht=3").find("widht = 3: unknown option"), std::string::npos);
  EXPECT_NE(message("v4l2:/dev/video0?width=1&width=2").find("'width' given twice"), std::string::npos);
  EXPECT_NE(message("v4l2:/dev/video0?undistort=yes").find("undistort = true: needs a calibration file"),
            std::string::npos);
  EXPECT_NE(message("aravis:1.2.3.4").find("not a v4l2: address"), std::string::npos);
}

TEST(V4l2Camera, MissingDeviceIsNamed) {
  const std::string e = openError("v4l2:/dev/video97");
  EXPECT_NE(e.find("v4l2:/dev/video97: no such device"), std::string::npos) << e;
}

TEST(V4l2Camera, NonDevicesAreRefusedWithTheReason) {
  const auto file = std::filesystem::temp_directory_path() / ("linenav-not-a-camera-" + std::to_string(::getpid()));
  std::ofstream(file) << "x";
  std::string e = openError("v4l2:" + file.string());
  std::filesystem::remove(file);
  EXPECT_NE(e.find(file.string() + ": not a character device"), std::string::npos) << e;

  e = openError("v4l2:/dev/null");
  EXPECT_NE(e.find("v4l2:/dev/null: not a V4L2 device"), std::string::npos) << e;
}

TEST(OpenCamera, UnknownSchemeListsTheKnownOnes) {
  const std::string e = openError("usb3:cam0");
  EXPECT_NE(e.find("unknown scheme 'usb3'"), std::string::npos) << e;
  EXPECT_NE(e.find("aravis"), std::string::npos) << e;
  EXPECT_NE(openError("novalue").find("expected scheme:target"), std::string::npos);
}

}  // namespace
}  // namespace linenav::camera
