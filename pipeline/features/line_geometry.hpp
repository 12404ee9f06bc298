// SPDX-License-Identifier: MIT
// Geometry of one detected line segment: pixel endpoints, direction and length, and the
// infinite line in normalized camera coordinates as (rho, theta) and homogeneous l.
//
// Conventions (every consumer relies on them):
// - Orientation: a segment runs from `a` to `b` such that the image is brighter on the side of
//   the normal n = (d_y, -d_x), d = (b - a) / |b - a| (pixel frame, x right, y down). The
//   polarity of an edge survives small viewpoint changes, so the same physical edge gets the
//   same orientation in nearby views.
// - (rho, theta): the line X cos(theta) + Y sin(theta) - rho = 0 (paper eq. (7)) in normalized
//   coordinates (X = (u - cx) / fx, Y = (v - cy) / fy), with (cos theta, sin theta) the
//   normalized-frame normal of the oriented segment (the same rotation of its direction as
//   above). theta follows the orientation, so rho is signed and the pair never flips to
//   (-rho, theta + pi) between views. theta lies in [-3pi/4, 5pi/4): the cut is 45 degrees
//   away from both vertical (theta ~ 0, pi) and horizontal (theta ~ +-pi/2) image lines, the
//   two families that fill a corridor, so they never straddle it. Differences of theta must
//   still be wrapped (core::wrapAngle) by whoever compares lines of arbitrary direction.
// - l = (cos theta, sin theta, -rho): homogeneous line with unit normal, l . (X, Y, 1) = 0.
#pragma once

#include <opencv2/core.hpp>

#include "linenav/core/types.hpp"

namespace linenav::features {

inline constexpr double kThetaMin = -0.75 * 3.14159265358979323846;  // theta in [kThetaMin, kThetaMin + 2 pi)

struct Segment {
  cv::Point2f a;          // start point, px
  cv::Point2f b;          // end point, px
  cv::Point2f direction;  // unit vector from a to b, px frame
  float length = 0.0F;    // px
  double rho = 0.0;       // normalized coordinates (unitless)
  double theta = 0.0;     // rad, in [kThetaMin, kThetaMin + 2 pi)
  cv::Vec3d l;            // (cos theta, sin theta, -rho)
  cv::Point2d an;         // a in normalized coordinates
  cv::Point2d bn;         // b in normalized coordinates
};

// Maps theta onto [kThetaMin, kThetaMin + 2 pi).
[[nodiscard]] double canonicalTheta(double theta) noexcept;

// Builds the full segment description from oriented pixel endpoints a -> b (brighter side
// already on the side of (d_y, -d_x)). Intrinsics must be valid.
[[nodiscard]] Segment makeSegment(cv::Point2f a, cv::Point2f b, const core::Intrinsics& K) noexcept;

// Pixel -> normalized camera coordinates (no distortion: the image is already undistorted).
[[nodiscard]] inline cv::Point2d normalizePoint(cv::Point2f p, const core::Intrinsics& K) noexcept {
  return {(p.x - K.cx) / K.fx, (p.y - K.cy) / K.fy};
}

}  // namespace linenav::features
