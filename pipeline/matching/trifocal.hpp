// SPDX-License-Identifier: MIT
// Trifocal tensor from line triplets (paper Sec. II-B, relation (1)):
//   (l2^T [T1, T2, T3] l3) [l1]_x = 0,
// i.e. the line transferred into view 1, l1'_i = l2^T T_i l3, is parallel to l1. Lines are
// homogeneous 3-vectors in normalized camera coordinates.
//
// trifocalFromLines is the normalized linear method (Hartley and Zisserman, Sec. 16.2): each
// triplet gives the three rows of [l1]_x (l2 (x) l3) . t = 0, of rank 2; we keep the two
// best-conditioned (dropping the row of l1's largest component), because always keeping the
// same two degenerates for image lines with that component dominant (horizontal lines, whose
// normal is (0, +-1), fill corridors). ransacTrifocal wraps it with an adaptive number of
// iterations, a line-transfer residual and a final re-estimate on the inliers, then (by
// default) a Levenberg-Marquardt refinement of that estimate on the geometric transfer error of
// its inliers (trifocal_refine.cpp), since the linear fits minimise an
// algebraic error that under endpoint noise keeps a tensor rejecting many true triplets.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace linenav::matching {

inline constexpr std::size_t kTrifocalMinLines = 13;

struct TrifocalTensor {
  std::array<Eigen::Matrix3d, 3> T;  // Frobenius norm of the stacked 27 entries is 1

  // l1' with components l2^T T_i l3 (not normalized).
  [[nodiscard]] Eigen::Vector3d transfer(const Eigen::Vector3d& l2, const Eigen::Vector3d& l3) const;
  // The line of view 2 (resp. 3) that relation (1) pairs with l1 and l3 (resp. l1 and l2): the
  // null vector of the rank-2 system [l1]_x (l2^T T l3) = 0 in the unknown line.
  [[nodiscard]] Eigen::Vector3d transferTo2(const Eigen::Vector3d& l1, const Eigen::Vector3d& l3) const;
  [[nodiscard]] Eigen::Vector3d transferTo3(const Eigen::Vector3d& l1, const Eigen::Vector3d& l2) const;
  // Relation (1) residual for unit-norm lines: |(l2^T T l3) x l1| / (|l2^T T l3|); 0 when the
  // transferred line equals l1. Independent of the scale of the inputs.
  [[nodiscard]] double relationResidual(const Eigen::Vector3d& l1, const Eigen::Vector3d& l2,
                                        const Eigen::Vector3d& l3) const;
};

// One line seen in three views, with the endpoints of its segment in each view (normalized
// coordinates), used by the transfer residual.
struct LineTriplet {
  Eigen::Vector3d l1;
  Eigen::Vector3d l2;
  Eigen::Vector3d l3;
  Eigen::Vector2d a1, b1;
  Eigen::Vector2d a2, b2;
  Eigen::Vector2d a3, b3;
};

// Linear estimate from >= 13 triplets (lines only). std::nullopt with fewer lines or when the
// system has no well-defined solution (all lines degenerate).
[[nodiscard]] std::optional<TrifocalTensor> trifocalFromLines(std::span<const Eigen::Vector3d> l1,
                                                              std::span<const Eigen::Vector3d> l2,
                                                              std::span<const Eigen::Vector3d> l3);
[[nodiscard]] std::optional<TrifocalTensor> trifocalFromLines(std::span<const LineTriplet> triplets);

// Line-transfer error (normalized units): for each view, the RMS distance of its segment's
// endpoints to the line transferred from the two other views; the result is the median of the
// three. A single transfer is ill-conditioned when the 3D line nearly contains the other two
// camera centres' baseline, which happens for different lines in different views; the median
// keeps the residual of a true triplet small while every transfer of a wrong triplet is off.
[[nodiscard]] double transferError(const TrifocalTensor& T, const LineTriplet& t);
// The three transfer errors (into views 1, 2, 3) separately.
[[nodiscard]] std::array<double, 3> transferErrors(const TrifocalTensor& T, const LineTriplet& t);

struct RansacOptions {
  // Max transfer error of an inlier, in pixels of the camera whose focal length (fx) the lines
  // were normalized with: threshold_px / focal_px in the lines' normalized units, so the
  // threshold means the same in the image of a 210 px wide-angle camera as in a 500 px one.
  double threshold_px = 2.0;
  double focal_px = 500.0;
  double confidence = 0.99;  // probability of drawing at least one all-inlier sample
  int max_iterations = 2000;
  int min_iterations = 10;
  std::uint64_t seed = 1;  // same seed and input give the same result
  // Refine the final estimate on its inliers by Levenberg-Marquardt on the geometric transfer
  // error (see the file comment); false = the linear refits alone.
  bool refine = true;
  // With refine: keep the kCandidates (8) best distinct hypotheses of the loop and give each
  // the whole geometric refinement, iterated (refine, collect the inliers again) until its
  // inlier set is stable; the best refined one wins (LO-RANSAC on the geometric error, applied
  // to the candidates rather than to the best linear one alone). Under noise the best linear
  // hypothesis is often not the one that refines furthest. It costs one refinement per
  // candidate (corridor frame, 60 triplets: 33 ms against 5.7 ms), too much for the 6 Hz
  // navigation frame, so it is off by default; false = only the final refinement of the best
  // linear hypothesis, with two passes on its inliers.
  bool local_optimization = false;

  [[nodiscard]] double threshold() const noexcept { return threshold_px / focal_px; }
};

struct RansacResult {
  TrifocalTensor tensor;
  std::vector<std::uint8_t> inliers;  // 1 for inlier, per input triplet
  std::size_t inlier_count = 0;
  double inlier_ratio = 0.0;          // inlier_count / triplets
  int iterations = 0;
  int local_optimizations = 0;  // hypotheses refined on the geometric error inside the loop
};

// std::nullopt with fewer than 13 triplets or when no sample gave a tensor with >= 13 inliers.
// Throws std::invalid_argument for a threshold_px or focal_px that is not > 0.
[[nodiscard]] std::optional<RansacResult> ransacTrifocal(std::span<const LineTriplet> triplets,
                                                         const RansacOptions& options = {});

}  // namespace linenav::matching
