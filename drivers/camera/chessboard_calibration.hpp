// SPDX-License-Identifier: MIT
// Calibrating a camera from views of a chessboard, as `linenav camera calibrate` does:
// OpenCV's findChessboardCorners and cornerSubPix per view, calibrateCamera over all of them
// (pinhole + radial-tangential k1 k2 p1 p2 k3), and a refusal of a result whose RMS
// reprojection error is above a limit. The result is written with writeCalibration()
// (calibration.hpp), the file every camera and `record import` read.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "linenav/core/types.hpp"
#include "linenav/drivers/camera/calibration.hpp"

namespace linenav::camera {

struct BoardSpec {
  int cols = 9;  // inner corners along a row
  int rows = 6;  // inner corners along a column
  double square_m = 0.025;
  [[nodiscard]] std::string text() const;  // "chessboard:9x6:0.025"
};
// "chessboard:COLSxROWS:SQUARE_M"; throws CalibrationError saying what is expected.
[[nodiscard]] BoardSpec parseBoard(const std::string& text);

// The board's inner corners in an 8-bit grey image, refined to subpixel, in OpenCV's row
// order; empty when the whole board is not seen.
[[nodiscard]] std::vector<cv::Point2f> findBoard(const cv::Mat& gray, const BoardSpec& board, bool fast_check = false);

struct CalibrationOptions {
  double max_rms_px = 1.0;  // refuse a result whose RMS reprojection error is above this
  int min_views = 8;        // refuse fewer board views
  bool fix_k3 = false;      // keep k3 = 0 (a normal lens seen in few views)
};

struct CalibrationResult {
  core::Intrinsics intrinsics;
  double rms_px = 0.0;              // over all corners of all views
  std::vector<double> view_rms_px;  // per view, in the order given
};

// calibrateCamera over the views (each a findBoard() result). Throws CalibrationError when
// there are fewer than options.min_views views or the solution is not a camera (focal
// lengths <= 0, principal point outside the image). Does not judge the RMS: see
// acceptCalibration().
[[nodiscard]] CalibrationResult calibrate(const std::vector<std::vector<cv::Point2f>>& views, cv::Size image_size,
                                          const BoardSpec& board, const CalibrationOptions& options = {});
// Throws CalibrationError when the RMS is above options.max_rms_px, with both figures.
void acceptCalibration(const CalibrationResult& result, const CalibrationOptions& options);

}  // namespace linenav::camera
