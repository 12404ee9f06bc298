// SPDX-License-Identifier: MIT
// The trifocal estimation's internals shared by trifocal.cpp (linear fit, RANSAC) and
// trifocal_refine.cpp (the Levenberg-Marquardt refinement of a hypothesis on its inliers'
// geometric transfer error): the triplets in normalized frames, their transfer errors and the
// refinement's entry point. Not part of the library's interface.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <span>

#include "linenav/pipeline/matching/trifocal.hpp"

namespace linenav::matching::detail {

using Vector27 = Eigen::Matrix<double, 27, 1>;

inline double pointLineRms(const Eigen::Vector3d& l, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  // Overflow is impossible for lines of image points, so the plain root replaces std::hypot,
  // which costs as much as the rest of this function.
  const double n2 = l.x() * l.x() + l.y() * l.y();
  if (!(n2 > 1e-300)) return std::numeric_limits<double>::infinity();
  const double da = l.x() * a.x() + l.y() * a.y() + l.z();
  const double db = l.x() * b.x() + l.y() * b.y() + l.z();
  return std::sqrt(0.5 * (da * da + db * db) / n2);
}

// adj(M) l, the line l' with M l' parallel to l: the solution of [l]_x M l' = 0. The cross
// product of two rows of [l]_x M is cof(M)^T applied to the cross product of the same rows of
// [l]_x, which is l times one of its components, so every candidate null vector of that rank-2
// system lies along adj(M) l; this computes it at a third of the cost of forming the system.
inline Eigen::Vector3d adjugateTimes(const Eigen::Matrix3d& M, const Eigen::Vector3d& l) {
  // Columns of adj(M) are cross products of M's rows: adj(M) l = sum_k l_k (row_{k+1} x row_{k+2}).
  const Eigen::Vector3d r0 = M.row(0).transpose();
  const Eigen::Vector3d r1 = M.row(1).transpose();
  const Eigen::Vector3d r2 = M.row(2).transpose();
  return l.x() * r1.cross(r2) + l.y() * r2.cross(r0) + l.z() * r0.cross(r1);
}

// Endpoints and lines of one triplet in the three normalized frames.
struct NormalizedTriplet {
  Eigen::Vector3d l[3];
  Eigen::Vector2d a[3];
  Eigen::Vector2d b[3];
};

// The three transfer errors in original units (each view's distances divided by its scale).
// The same transfers as TrifocalTensor::transfer, transferTo2 and transferTo3, sharing the
// products T_i l3 between the first two.
inline std::array<double, 3> errorsNormalized(const TrifocalTensor& T, const NormalizedTriplet& t,
                                              const double inv_s[3]) {
  Eigen::Matrix3d M3;  // rows (T_i l3)^T
  Eigen::Matrix3d M2;  // rows l2^T T_i
  for (int i = 0; i < 3; ++i) {
    M3.row(i) = (T.T[i] * t.l[2]).transpose();
    M2.row(i) = t.l[1].transpose() * T.T[i];
  }
  return {pointLineRms(M3 * t.l[1], t.a[0], t.b[0]) * inv_s[0],
          pointLineRms(adjugateTimes(M3, t.l[0]), t.a[1], t.b[1]) * inv_s[1],
          pointLineRms(adjugateTimes(M2, t.l[0]), t.a[2], t.b[2]) * inv_s[2]};
}

// One view's transfer of one triplet: its two endpoint distances (original units) and their
// gradients in the tensor's 27 entries.
struct ViewResidual {
  bool ok = false;
  double d[2] = {0.0, 0.0};
  Vector27 g[2];
};

// The refinement's buffers, kept across calls by the caller.
struct RefineScratch {
  Eigen::Matrix<double, Eigen::Dynamic, 27> J;
  Eigen::VectorXd r;
  std::array<ViewResidual, 3> views;
};

// Levenberg-Marquardt from Tn (a tensor of the normalized frames) over the triplets `use` of m,
// inlier scale c (normalized units), the two best views of each triplet only when best2, at
// most max_iterations steps; std::nullopt when Tn has no cameras or too few triplets.
std::optional<TrifocalTensor> refineTransfer(const TrifocalTensor& Tn, std::span<const NormalizedTriplet> m,
                                             std::span<const std::size_t> use, const double inv_s[3], double c,
                                             bool best2, RefineScratch& scratch, int max_iterations);

}  // namespace linenav::matching::detail
