// SPDX-License-Identifier: MIT
// UVC webcams and other Video4Linux2 capture devices, behind the Camera face, for users
// without a GenICam camera. Talks to the kernel directly (mmap streaming I/O) so frames are
// stamped by the driver on CLOCK_MONOTONIC (= our steady clock) and written straight into
// the caller's buffer.
//
// Pixel formats, in order of preference: GREY (copied), YUYV / UYVY (the Y samples are
// the gray image), MJPEG (decoded to gray with OpenCV; the decoder allocates internally).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "linenav/drivers/camera/calibration.hpp"
#include "linenav/drivers/camera/camera.hpp"

namespace linenav::camera {

struct V4l2Config {
  std::string device;  // /dev/videoN
  int width = 640;
  int height = 480;
  double fps = 30.0;
  std::string fourcc;                 // force a format (GREY, YUYV, UYVY, MJPG); empty = best available
  int buffers = 4;                    // driver buffers (mmap)
  std::optional<int> exposure_100us;  // V4L2 absolute exposure (100 us units); empty = auto
  std::string calibration;
  bool undistort = false;
};

// From `v4l2:/dev/videoN[?key=value&...]`; keys: width height fps fourcc buffers
// exposure_100us (or "auto") calibration undistort.
[[nodiscard]] V4l2Config parseV4l2Uri(const std::string& uri, const OpenOptions& options = {});

class V4l2Camera final : public Camera {
 public:
  // Throws CameraError naming the device: missing, not a capture device, no usable format.
  explicit V4l2Camera(V4l2Config config);
  ~V4l2Camera() override;

  [[nodiscard]] GrabResult grab(cv::Mat& out, core::Duration timeout) override;
  [[nodiscard]] const core::Intrinsics& intrinsics() const override { return intrinsics_; }
  [[nodiscard]] std::string describe() const override;
  [[nodiscard]] CameraCounters counters() const override { return counters_; }

 private:
  struct Mapped {
    void* start = nullptr;
    std::size_t length = 0;
  };
  void close() noexcept;

  V4l2Config config_;
  int fd_ = -1;
  std::uint32_t pixelformat_ = 0;
  int width_ = 0;
  int height_ = 0;
  std::uint32_t bytesperline_ = 0;
  double fps_ = 0.0;
  std::string card_;
  std::vector<Mapped> buffers_;
  bool streaming_ = false;
  core::Intrinsics intrinsics_;
  std::optional<Undistorter> undistorter_;
  cv::Mat raw_;
  CameraCounters counters_;
  std::uint64_t last_sequence_ = 0;
  bool have_sequence_ = false;
};

}  // namespace linenav::camera
