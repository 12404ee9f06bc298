// SPDX-License-Identifier: MIT
// Lens undistortion in the extraction path: a camera whose intrinsics carry distortion
// (OpenCV k1 k2 p1 p2 k3) bends straight edges, which EDLines then breaks into short
// pieces or fits badly. The image is remapped before detection with maps computed once.
//
// Guarantees:
// - The undistorted camera keeps the calibrated fx, fy, cx, cy and has no distortion
//   (undistortedModel()). Segment endpoints are pixels of that camera, so (rho, theta) from
//   features::makeSegment with the calibrated intrinsics are those of the undistorted model,
//   and a map that stores the calibrated (distorted) intrinsics recomputes the same geometry
//   on load and validates against the same camera.
// - Output pixels whose source lies outside the sensor are filled by replicating the border
//   (no artificial black edge to detect); covers() tells whether a segment lies in the area
//   the sensor really saw, so the extractor can drop segments on the filled corners.
// - After construction apply() allocates nothing (its output buffer is kept).
#pragma once

#include <opencv2/core.hpp>

#include "linenav/core/types.hpp"

namespace linenav::features {

// The camera the undistorted images come from: `K` without its distortion.
[[nodiscard]] core::Intrinsics undistortedModel(const core::Intrinsics& K) noexcept;

class LensUndistortion {
 public:
  // Throws std::invalid_argument when the intrinsics are invalid.
  explicit LensUndistortion(const core::Intrinsics& distorted);

  // Undistorts an 8-bit grey image of the intrinsics' size into the internal buffer and
  // returns it (valid until the next call).
  const cv::Mat& apply(const cv::Mat& gray);
  // The image the last apply() produced.
  [[nodiscard]] const cv::Mat& last() const noexcept { return out_; }

  // True when both endpoints and the midpoint of segment a-b (undistorted pixels) lie at
  // least a few pixels inside the area the sensor saw.
  [[nodiscard]] bool covers(cv::Point2f a, cv::Point2f b) const noexcept;

  [[nodiscard]] const core::Intrinsics& model() const noexcept { return model_; }
  // 255 where the undistorted image shows sensor pixels (eroded by the margin), else 0.
  [[nodiscard]] const cv::Mat& validMask() const noexcept { return valid_; }

 private:
  [[nodiscard]] bool inside(cv::Point2f p) const noexcept;

  core::Intrinsics model_;
  cv::Mat map1_;  // CV_16SC2 fixed-point maps: the fastest form for cv::remap
  cv::Mat map2_;
  cv::Mat out_;
  cv::Mat valid_;
};

}  // namespace linenav::features
