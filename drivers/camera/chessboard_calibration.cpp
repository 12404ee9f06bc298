// SPDX-License-Identifier: MIT
// Chessboard calibration; see chessboard_calibration.hpp.
#include "linenav/drivers/camera/chessboard_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace linenav::camera {

std::string BoardSpec::text() const {
  char buf[96];
  std::snprintf(buf, sizeof buf, "chessboard:%dx%d:%g", cols, rows, square_m);
  return buf;
}

BoardSpec parseBoard(const std::string& text) {
  const std::string expected =
      "expected chessboard:COLSxROWS:SQUARE_M (inner corners, square side in metres), e.g. "
      "chessboard:9x6:0.025";
  BoardSpec b;
  const std::size_t c1 = text.find(':');
  const std::size_t c2 = c1 == std::string::npos ? std::string::npos : text.find(':', c1 + 1);
  if (c2 == std::string::npos || text.substr(0, c1) != "chessboard") {
    throw CalibrationError("--board " + text + ": " + expected);
  }
  const std::string dims = text.substr(c1 + 1, c2 - c1 - 1);
  const std::string square = text.substr(c2 + 1);
  const std::size_t x = dims.find('x');
  try {
    std::size_t used_c = 0;
    std::size_t used_r = 0;
    std::size_t used_s = 0;
    if (x == std::string::npos) throw std::invalid_argument(dims);
    b.cols = std::stoi(dims.substr(0, x), &used_c);
    b.rows = std::stoi(dims.substr(x + 1), &used_r);
    b.square_m = std::stod(square, &used_s);
    if (used_c != x || used_r != dims.size() - x - 1 || used_s != square.size()) throw std::invalid_argument(text);
  } catch (const std::exception&) {
    throw CalibrationError("--board " + text + ": " + expected);
  }
  if (b.cols < 3 || b.rows < 3 || b.cols > 100 || b.rows > 100) {
    throw CalibrationError("--board " + text + ": a board needs 3 to 100 inner corners each way");
  }
  if (!(b.square_m > 0.0) || !(b.square_m < 1.0)) {
    throw CalibrationError("--board " + text + ": square side " + square + " m: must be in (0, 1)");
  }
  return b;
}

std::vector<cv::Point2f> findBoard(const cv::Mat& gray, const BoardSpec& board, bool fast_check) {
  if (gray.type() != CV_8UC1) throw CalibrationError("findBoard: expected an 8-bit grey image");
  std::vector<cv::Point2f> corners;
  const int flags =
      cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | (fast_check ? cv::CALIB_CB_FAST_CHECK : 0);
  if (!cv::findChessboardCorners(gray, cv::Size(board.cols, board.rows), corners, flags)) return {};
  // The search window scales with the squares' size in the image, so small boards are not
  // pulled onto a neighbouring corner: a third of the closest corner spacing, 2..11 px.
  double spacing = 1e9;
  for (int r = 0; r < board.rows; ++r) {
    for (int c = 0; c + 1 < board.cols; ++c) {
      const std::size_t i = static_cast<std::size_t>(r * board.cols + c);
      spacing = std::min(spacing, static_cast<double>(cv::norm(corners[i + 1] - corners[i])));
    }
  }
  const int win = std::clamp(static_cast<int>(spacing / 3.0), 2, 11);
  cv::cornerSubPix(gray, corners, cv::Size(win, win), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-3));
  return corners;
}

CalibrationResult calibrate(const std::vector<std::vector<cv::Point2f>>& views, cv::Size size, const BoardSpec& board,
                            const CalibrationOptions& options) {
  if (static_cast<int>(views.size()) < options.min_views) {
    throw CalibrationError("calibration: " + std::to_string(views.size()) + " board views, at least " +
                           std::to_string(options.min_views) +
                           " are needed (show the board in more places and at more angles)");
  }
  std::vector<cv::Point3f> model;
  for (int r = 0; r < board.rows; ++r) {
    for (int c = 0; c < board.cols; ++c) {
      model.emplace_back(static_cast<float>(c * board.square_m), static_cast<float>(r * board.square_m), 0.0F);
    }
  }
  const std::vector<std::vector<cv::Point3f>> object(views.size(), model);
  cv::Mat k = cv::Mat::eye(3, 3, CV_64F);
  cv::Mat d = cv::Mat::zeros(5, 1, CV_64F);
  std::vector<cv::Mat> rvecs;
  std::vector<cv::Mat> tvecs;
  CalibrationResult out;
  const int flags = options.fix_k3 ? cv::CALIB_FIX_K3 : 0;
  out.rms_px = cv::calibrateCamera(object, views, size, k, d, rvecs, tvecs, flags,
                                   cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  for (std::size_t v = 0; v < views.size(); ++v) {
    std::vector<cv::Point2f> projected;
    cv::projectPoints(model, rvecs[v], tvecs[v], k, d, projected);
    double sum = 0.0;
    for (std::size_t i = 0; i < projected.size(); ++i) {
      const cv::Point2f e = projected[i] - views[v][i];
      sum += e.dot(e);
    }
    out.view_rms_px.push_back(std::sqrt(sum / static_cast<double>(projected.size())));
  }
  core::Intrinsics& in = out.intrinsics;
  in.width = size.width;
  in.height = size.height;
  in.fx = k.at<double>(0, 0);
  in.fy = k.at<double>(1, 1);
  in.cx = k.at<double>(0, 2);
  in.cy = k.at<double>(1, 2);
  for (int i = 0; i < 5; ++i) in.distortion[static_cast<std::size_t>(i)] = d.at<double>(i);
  if (!(in.fx > 0.0) || !(in.fy > 0.0) || in.cx < 0.0 || in.cx > size.width || in.cy < 0.0 || in.cy > size.height) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "calibration: the solution is not a camera (fx %.1f fy %.1f cx %.1f cy %.1f)", in.fx,
                  in.fy, in.cx, in.cy);
    throw CalibrationError(buf);
  }
  return out;
}

void acceptCalibration(const CalibrationResult& result, const CalibrationOptions& options) {
  if (!(result.rms_px <= options.max_rms_px)) {
    char buf[300];
    std::snprintf(buf, sizeof buf,
                  "calibration: RMS reprojection error %.3f px is above the limit %.3f px: refused (blurred or "
                  "moving views, a bent board or a wrong --board; the worst views are listed above)",
                  result.rms_px, options.max_rms_px);
    throw CalibrationError(buf);
  }
}

}  // namespace linenav::camera
