// Camera intrinsics from calibration files, and undistortion with maps computed once.
//
// Two file shapes are read:
// - OpenCV FileStorage YAML/XML as OpenCV's calibration tool (samples/cpp/calibration.cpp)
//   writes it: camera_matrix and distortion_coefficients as !!opencv-matrix, image_width and
//   image_height as integers;
// - JSON with CameraMatrix (3x3 nested arrays) and DistortionCoefficients (4, 5, 8, 12 or 14
//   numbers; only k1 k2 p1 p2 k3 are kept, the rest must be zero), optionally ImageSize
//   [width, height] or image_width/image_height.
// When the file names no image size, the caller's size is used. Every problem is a
// CalibrationError naming the file and the field.
#pragma once

#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>

#include "linenav/core/types.hpp"

namespace linenav::camera {

class CalibrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// `fallback_size` is used when the file does not state the image size; a zero size then
// makes a missing size an error.
[[nodiscard]] core::Intrinsics loadIntrinsics(const std::string& path, cv::Size fallback_size = {});

// Removes lens distortion with cv::remap on maps computed once in the constructor.
// The output camera keeps the input's focal lengths and principal point (alpha < 0) or
// uses cv::getOptimalNewCameraMatrix with the given alpha in [0, 1].
class Undistorter {
 public:
  explicit Undistorter(const core::Intrinsics& distorted, double alpha = -1.0);

  // `out` is written in place when it already has the input's size and type; `in` and `out`
  // must not share memory.
  void apply(const cv::Mat& in, cv::Mat& out) const;

  // Intrinsics of the images apply() produces (no distortion).
  [[nodiscard]] const core::Intrinsics& output() const noexcept { return output_; }
  [[nodiscard]] const core::Intrinsics& input() const noexcept { return input_; }

 private:
  core::Intrinsics input_;
  core::Intrinsics output_;
  cv::Mat map1_;  // CV_16SC2 fixed-point maps: the fastest form for cv::remap
  cv::Mat map2_;
};

[[nodiscard]] cv::Matx33d cameraMatrix(const core::Intrinsics& intrinsics);

}  // namespace linenav::camera
