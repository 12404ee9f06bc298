// SPDX-License-Identifier: MIT
// Undistortion maps and the valid-area test; see undistort.hpp.
#include "linenav/pipeline/features/undistort.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

namespace linenav::features {

namespace {

// EDLines smooths (sigma 1) and takes gradients over a 3x3 window, so pixels this close to
// the filled area still see it.
constexpr int kMarginPx = 3;

}  // namespace

core::Intrinsics undistortedModel(const core::Intrinsics& K) noexcept {
  core::Intrinsics m = K;
  m.distortion.fill(0.0);
  return m;
}

LensUndistortion::LensUndistortion(const core::Intrinsics& distorted) : model_(undistortedModel(distorted)) {
  if (!distorted.valid()) {
    throw std::invalid_argument("features::LensUndistortion: intrinsics invalid (need width, height > 0, fx, fy > 0)");
  }
  const cv::Size size(distorted.width, distorted.height);
  const cv::Matx33d k(distorted.fx, 0.0, distorted.cx, 0.0, distorted.fy, distorted.cy, 0.0, 0.0, 1.0);
  const std::vector<double> d(distorted.distortion.begin(), distorted.distortion.end());
  // New camera = old camera matrix: the undistorted model keeps fx, fy, cx, cy.
  cv::initUndistortRectifyMap(k, d, cv::noArray(), k, size, CV_16SC2, map1_, map2_);
  out_.create(size, CV_8UC1);

  // Where the maps sample inside the sensor: remap an all-white image with a black border.
  const cv::Mat white(size, CV_8UC1, cv::Scalar(255));
  cv::Mat seen;
  cv::remap(white, seen, map1_, map2_, cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::erode(seen, valid_, cv::getStructuringElement(cv::MORPH_RECT, {2 * kMarginPx + 1, 2 * kMarginPx + 1}), {-1, -1},
            1, cv::BORDER_CONSTANT, cv::Scalar(0));
}

const cv::Mat& LensUndistortion::apply(const cv::Mat& gray) {
  // BORDER_REPLICATE: a constant fill would put a strong artificial edge around the corners.
  cv::remap(gray, out_, map1_, map2_, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  return out_;
}

bool LensUndistortion::inside(cv::Point2f p) const noexcept {
  const int x = static_cast<int>(std::lround(p.x));
  const int y = static_cast<int>(std::lround(p.y));
  if (x < 0 || y < 0 || x >= valid_.cols || y >= valid_.rows) return false;
  return valid_.at<std::uint8_t>(y, x) != 0;
}

bool LensUndistortion::covers(cv::Point2f a, cv::Point2f b) const noexcept {
  return inside(a) && inside(b) && inside((a + b) * 0.5F);
}

}  // namespace linenav::features
