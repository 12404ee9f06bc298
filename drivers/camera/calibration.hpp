// SPDX-License-Identifier: MIT
// Camera intrinsics from calibration files, the calibration file we write, and undistortion
// with maps computed once. This is the one reader and writer of calibration files: the
// cameras (calibration: in the config), `record import` and `camera calibrate` use it.
//
// Read: OpenCV FileStorage YAML, XML or JSON (what cv::FileStorage and OpenCV's calibration
// sample write; YAML without the "%YAML:1.0" line, e.g. a ROS camera_info file, too), and
// the JSON shapes of common calibration scripts. Key names are matched ignoring case, '_'
// and '-':
//   camera matrix   camera_matrix, CameraMatrix, K, mtx, intrinsic_matrix: 3x3 as an
//                   opencv-matrix, {rows, cols, data}, nested rows or 9 numbers, or
//                   {fx, fy, cx, cy}
//   distortion      dist_coeffs, distortion_coefficients, DistortionCoefficients, D, dist,
//                   distortion: 4, 5, 8, 12 or 14 numbers, flat or nested ([[k1, k2, p1, p2,
//                   k3]] or one per row), an opencv-matrix / {rows, cols, data}, or
//                   {k1, k2, p1, p2, k3}; only k1 k2 p1 p2 k3 are modelled, the rest must be 0
//   model           distortion_model / camera_model / model: plumb_bob, radtan, pinhole,
//                   rational_polynomial (others, e.g. equidistant, are refused)
//   image size      image_width + image_height, resolution or image_size ([w, h] or
//                   {width, height}); when absent the caller's size is used
// Known metadata (RMS, avg_reprojection_error, NewCameraMatrix, ROI, flags, board sizes,
// projection/rectification matrices, ...) is read past and listed. Any other key that
// holds numbers, a list or a map, or whose name speaks of distortion, coefficients or a
// model, is refused naming it: a distortion we do not understand is never dropped. Two keys
// for the same thing with different values are refused too. Every problem is a
// CalibrationError naming the file and the field.
#pragma once

#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "linenav/core/types.hpp"

namespace linenav::camera {

class CalibrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What a calibration file held, and where each part came from.
struct CalibrationFile {
  core::Intrinsics intrinsics;
  std::string matrix_key;            // key the camera matrix was read from
  std::string distortion_key;        // empty: the file names no distortion (all zero)
  std::string size_key;              // empty: the caller's size was used
  std::vector<std::string> ignored;  // metadata keys read past
};

// `fallback_size` is used when the file does not state the image size; a zero size then
// makes a missing size an error.
[[nodiscard]] CalibrationFile readCalibration(const std::string& path, cv::Size fallback_size = {});
[[nodiscard]] core::Intrinsics loadIntrinsics(const std::string& path, cv::Size fallback_size = {});

// One line for a person: "k1 0.19942 k2 -0.20736 p1 0.00070 p2 0.00081 k3 0.04788 (from
// DistortionCoefficients)", "none (the file names no distortion)" or "zero (from D)".
[[nodiscard]] std::string describeDistortion(const CalibrationFile& file);

// What `linenav camera calibrate` measured, written beside the intrinsics.
struct CalibrationReport {
  double rms_px = 0.0;  // RMS reprojection error over all corners
  int views = 0;        // board views used
  std::string board;    // e.g. "chessboard:9x6:0.025"
  std::string source;   // device address or image folder
};

// Writes an OpenCV FileStorage YAML (camera_matrix and distortion_coefficients as
// opencv-matrix, image_width, image_height, as OpenCV's calibration sample does) that
// readCalibration() reads back exactly. Durable: a temporary file fsynced and renamed.
void writeCalibration(const std::string& path, const core::Intrinsics& intrinsics, const CalibrationReport& report);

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
