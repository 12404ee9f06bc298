// SPDX-License-Identifier: MIT
// Segment geometry and the canonical (rho, theta); conventions in line_geometry.hpp.
#include "linenav/pipeline/features/line_geometry.hpp"

#include <cmath>
#include <numbers>

namespace linenav::features {

double canonicalTheta(double theta) noexcept {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  double t = std::fmod(theta - kThetaMin, kTwoPi);
  if (t < 0.0) t += kTwoPi;
  // fmod can return exactly 2 pi after the addition for tiny negative t.
  if (t >= kTwoPi) t -= kTwoPi;
  return kThetaMin + t;
}

Segment makeSegment(cv::Point2f a, cv::Point2f b, const core::Intrinsics& K) noexcept {
  Segment s;
  s.a = a;
  s.b = b;
  const cv::Point2f d = b - a;
  s.length = std::hypot(d.x, d.y);
  s.direction = s.length > 0.0F ? d * (1.0F / s.length) : cv::Point2f(1.0F, 0.0F);

  const cv::Point2d an = normalizePoint(a, K);
  const cv::Point2d bn = normalizePoint(b, K);
  s.an = an;
  s.bn = bn;
  cv::Point2d dn = bn - an;
  const double len_n = std::hypot(dn.x, dn.y);
  dn = len_n > 0.0 ? dn * (1.0 / len_n) : cv::Point2d(1.0, 0.0);
  // Same rotation as in the pixel frame, so the normal points to the brighter side.
  const cv::Point2d n(dn.y, -dn.x);
  s.theta = canonicalTheta(std::atan2(n.y, n.x));
  const double c = std::cos(s.theta);
  const double sn = std::sin(s.theta);
  s.rho = c * an.x + sn * an.y;
  s.l = cv::Vec3d(c, sn, -s.rho);
  return s;
}

}  // namespace linenav::features
