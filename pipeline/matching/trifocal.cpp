// SPDX-License-Identifier: MIT
// Normalized linear trifocal tensor from lines and its RANSAC wrapper (see trifocal.hpp).
#include "linenav/pipeline/matching/trifocal.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include "linenav/pipeline/matching/trifocal_refine.hpp"

namespace linenav::matching {

namespace {

using detail::adjugateTimes;
using detail::errorsNormalized;
using detail::NormalizedTriplet;
using detail::pointLineRms;
using detail::RefineScratch;
using detail::refineTransfer;
using detail::Vector27;
using Row27 = Eigen::Matrix<double, 1, 27>;

// Point similarity x' = s (x - t) of one view, chosen from the lines themselves: t is the
// point closest (least squares) to all lines and s makes the RMS distance of the lines to it 1,
// the line analogue of Hartley's point normalization.
struct Normalization {
  double s = 1.0;
  Eigen::Vector2d t = Eigen::Vector2d::Zero();

  [[nodiscard]] Eigen::Vector3d line(const Eigen::Vector3d& l) const {
    // l' = H^-T l, up to scale, with H = [s 0 -s tx; 0 s -s ty; 0 0 1].
    const double n = std::hypot(l.x(), l.y());
    const Eigen::Vector3d u = l / n;
    return {u.x(), u.y(), s * (u.z() + u.x() * t.x() + u.y() * t.y())};
  }
  [[nodiscard]] Eigen::Vector2d point(const Eigen::Vector2d& x) const { return s * (x - t); }
  [[nodiscard]] Eigen::Matrix3d H() const {
    Eigen::Matrix3d h;
    h << s, 0.0, -s * t.x(), 0.0, s, -s * t.y(), 0.0, 0.0, 1.0;
    return h;
  }
};

template <typename Get>
Normalization normalizationOf(std::size_t n, Get get) {
  Eigen::Matrix2d M = Eigen::Matrix2d::Zero();
  Eigen::Vector2d r = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d& l = get(i);
    const double norm = std::hypot(l.x(), l.y());
    const Eigen::Vector3d u = l / norm;
    M += u.head<2>() * u.head<2>().transpose();
    r -= u.head<2>() * u.z();
  }
  Normalization out;
  // Nearly parallel lines leave t undetermined along their direction; the pseudo-inverse picks
  // the smallest shift.
  Eigen::JacobiSVD<Eigen::Matrix2d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  svd.setThreshold(1e-9);
  out.t = svd.solve(r);
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d& l = get(i);
    const double norm = std::hypot(l.x(), l.y());
    const double c = (l.z() + l.x() * out.t.x() + l.y() * out.t.y()) / norm;
    sum += c * c;
  }
  const double rms = std::sqrt(sum / static_cast<double>(n));
  out.s = rms > 1e-12 ? 1.0 / rms : 1.0;
  return out;
}

// The two best-conditioned rows of [l1]_x (l2 (x) l3) for one triplet: drop the row k of
// l1's largest |component|, whose row of [l1]_x has the smallest norm.
void tripletRows(const Eigen::Vector3d& l1, const Eigen::Vector3d& l2, const Eigen::Vector3d& l3, Row27& r0,
                 Row27& r1) {
  Eigen::Matrix3d X;
  X << 0.0, -l1.z(), l1.y(), l1.z(), 0.0, -l1.x(), -l1.y(), l1.x(), 0.0;
  int drop = 0;
  l1.cwiseAbs().maxCoeff(&drop);
  Eigen::Matrix3d outer = l2 * l3.transpose();  // (j, m) -> l2_j l3_m
  Row27* rows[2] = {&r0, &r1};
  int out = 0;
  for (int k = 0; k < 3; ++k) {
    if (k == drop) continue;
    Row27& row = *rows[out++];
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        for (int m = 0; m < 3; ++m) row(i * 9 + j * 3 + m) = X(k, i) * outer(j, m);
      }
    }
  }
}

TrifocalTensor tensorFromVector(const Vector27& t) {
  TrifocalTensor T;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      for (int m = 0; m < 3; ++m) T.T[i](j, m) = t(i * 9 + j * 3 + m);
    }
  }
  return T;
}

// T_k = sum_i H1(i,k) H2^-1 T'_i H3^-T, from l = H^T l' in each view; then unit Frobenius norm.
TrifocalTensor denormalize(const TrifocalTensor& Tn, const Normalization& n1, const Normalization& n2,
                           const Normalization& n3) {
  const Eigen::Matrix3d H1 = n1.H();
  const Eigen::Matrix3d H2inv = n2.H().inverse();
  const Eigen::Matrix3d H3invT = n3.H().inverse().transpose();
  TrifocalTensor T;
  double norm2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    Eigen::Matrix3d acc = Eigen::Matrix3d::Zero();
    for (int i = 0; i < 3; ++i) acc += H1(i, k) * Tn.T[i];
    T.T[k] = H2inv * acc * H3invT;
    norm2 += T.T[k].squaredNorm();
  }
  const double inv = 1.0 / std::sqrt(norm2);
  for (auto& m : T.T) m *= inv;
  return T;
}

// The inverse of denormalize: the tensor of the normalized frames.
TrifocalTensor normalize(const TrifocalTensor& T, const Normalization& n1, const Normalization& n2,
                         const Normalization& n3) {
  const Eigen::Matrix3d H1inv = n1.H().inverse();
  const Eigen::Matrix3d H2 = n2.H();
  const Eigen::Matrix3d H3T = n3.H().transpose();
  TrifocalTensor Tn;
  double norm2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    Eigen::Matrix3d acc = Eigen::Matrix3d::Zero();
    for (int i = 0; i < 3; ++i) acc += H1inv(i, k) * T.T[i];
    Tn.T[k] = H2 * acc * H3T;
    norm2 += Tn.T[k].squaredNorm();
  }
  const double inv = 1.0 / std::sqrt(norm2);
  for (auto& m : Tn.T) m *= inv;
  return Tn;
}

double median3(double a, double b, double c) { return std::max(std::min(a, b), std::min(std::max(a, b), c)); }

// Unit eigenvector of the smallest eigenvalue of a symmetric positive semi-definite M. The
// eigenvalues alone (tridiagonalization without accumulating its rotations, then implicit QR on
// the tridiagonal) cost a fraction of the full decomposition; inverse iteration shifted just
// below the smallest one then converges by a factor of about 1e-6 per step from `v`, any vector
// not orthogonal to the answer (a previous estimate of it converges in two or three steps). A
// near-double smallest eigenvalue, a failed factorization or no convergence falls back to the
// full decomposition.
template <int N>
Eigen::Matrix<double, N, 1> smallestEigenvector(const Eigen::Matrix<double, N, N>& M, Eigen::Matrix<double, N, 1> v) {
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, N>;
  const Eigen::SelfAdjointEigenSolver<Mat> values(M, Eigen::EigenvaluesOnly);
  const double start_norm = v.norm();
  if (values.info() == Eigen::Success && start_norm > 0.0 && std::isfinite(start_norm)) {
    const Vec& ev = values.eigenvalues();  // increasing
    const double scale = std::max(std::abs(ev(0)), std::abs(ev(N - 1)));
    const double gap = ev(1) - ev(0);
    const double delta = std::max(1e-6 * gap, 1e-13 * scale);
    if (gap > 1e-10 * scale && delta < 1e-2 * gap) {
      const Eigen::LLT<Mat> llt(M - (ev(0) - delta) * Mat::Identity());
      if (llt.info() == Eigen::Success) {
        v /= start_norm;
        for (int k = 0; k < 8; ++k) {
          Vec w = llt.solve(v);
          const double n = w.norm();
          if (!(n > 0.0) || !std::isfinite(n)) break;
          w /= n;
          const double c = w.dot(v);
          v = c < 0.0 ? Vec(-w) : w;
          if (std::abs(c) > 1.0 - 1e-15) return v;  // the step no longer turns v
        }
      }
    }
  }
  const Eigen::SelfAdjointEigenSolver<Mat> eig(M);
  return eig.eigenvectors().col(0);
}

// Algebraic minimization with the epipoles of `Tn` held fixed (Hartley and Zisserman,
// Alg. 16.2): T_i = a_i e''^T - e' b_i^T is linear in the cameras' 18 entries, so the tensor
// minimizing the algebraic error t^T AtA t over |t| = 1 among geometrically valid tensors is an
// eigenvector of a 15 x 15 matrix. The linear solution alone is not a valid tensor and, with
// noise, its transfers into views 2 and 3 are far off; this one is valid by construction.
std::optional<TrifocalTensor> constrainToEpipoles(const Vector27& t_lin, const Eigen::Matrix<double, 27, 27>& AtA) {
  const TrifocalTensor Tn = tensorFromVector(t_lin);
  Eigen::Matrix3d U;
  Eigen::Matrix3d V;
  for (int i = 0; i < 3; ++i) {
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(Tn.T[i], Eigen::ComputeFullU | Eigen::ComputeFullV);
    U.row(i) = svd.matrixU().col(2).transpose();
    V.row(i) = svd.matrixV().col(2).transpose();
  }
  const Eigen::Vector3d e2 = Eigen::JacobiSVD<Eigen::Matrix3d>(U, Eigen::ComputeFullV).matrixV().col(2);
  const Eigen::Vector3d e3 = Eigen::JacobiSVD<Eigen::Matrix3d>(V, Eigen::ComputeFullV).matrixV().col(2);
  if (!e2.allFinite() || !e3.allFinite()) return std::nullopt;
  // T_i = a_i e3^T - e2 b_i^T: slice i of the tensor (its 9 entries (j, k) at j * 3 + k) lies in
  // the span of e_j (x) e3 (j = 0..2) and e2 (x) p (p orthogonal to e3), the same 5-dimensional
  // space for every slice (e2 (x) e3 belongs to both families, hence 18 - 3 = 15 parameters).
  // With unit epipoles those 5 vectors are orthonormal, so the basis of the whole constrained
  // space is block diagonal and no decomposition is needed to find it.
  int axis = 0;
  e3.cwiseAbs().minCoeff(&axis);
  const Eigen::Vector3d p1 = e3.cross(Eigen::Vector3d::Unit(axis)).normalized();
  const Eigen::Vector3d p2 = e3.cross(p1);
  Eigen::Matrix<double, 9, 5> B = Eigen::Matrix<double, 9, 5>::Zero();
  for (int j = 0; j < 3; ++j) {
    for (int k = 0; k < 3; ++k) {
      B(j * 3 + k, j) = e3(k);
      B(j * 3 + k, 3) = e2(j) * p1(k);
      B(j * 3 + k, 4) = e2(j) * p2(k);
    }
  }
  // G = U^T AtA U and U^T t_lin for U = diag(B, B, B), block by block.
  Eigen::Matrix<double, 15, 15> G;
  Eigen::Matrix<double, 15, 1> y0;
  for (int a = 0; a < 3; ++a) {
    y0.segment<5>(5 * a) = B.transpose() * t_lin.segment<9>(9 * a);
    for (int b = a; b < 3; ++b) {
      const Eigen::Matrix<double, 5, 5> g = B.transpose() * AtA.block<9, 9>(9 * a, 9 * b) * B;
      G.block<5, 5>(5 * a, 5 * b) = g;
      if (b != a) G.block<5, 5>(5 * b, 5 * a) = g.transpose();
    }
  }
  const Eigen::Matrix<double, 15, 1> y = smallestEigenvector<15>(G, y0);
  Vector27 t;
  for (int a = 0; a < 3; ++a) t.segment<9>(9 * a) = B * y.segment<5>(5 * a);
  return tensorFromVector(t);
}

// One pass of the refinement: the triplets whose median transfer error is below
// wide * threshold, the two best views of each triplet only or all three, the Cauchy scale in
// thresholds and the iteration budget.
struct RefineStep {
  double wide;
  bool best2;
  double c;
  int iterations;
};
// The final refinement: a wide first pass at twice the threshold (a true triplet may lie beyond
// the threshold of the rough linear tensor; the loss keeps the wrong ones among them from
// pulling), then passes on the inliers of the estimate so far. From the second pass on, the
// worst view of each triplet is left out, as the score's median does: the transfer into one
// view of a line whose 3D line nearly contains the two other cameras' centres is
// ill-conditioned, and a least-squares fit over all three views bends the tensor towards such
// views. After these, kStablePass repeats (refine on the inliers, collect them again) until the
// inlier set no longer changes, at most kMaxStablePasses times.
constexpr std::array<RefineStep, 3> kRefineSteps{{{2.0, false, 2.0, 30}, {1.5, false, 1.0, 30}, {1.0, true, 1.0, 30}}};
constexpr RefineStep kStablePass{1.0, true, 1.0, 30};
// Without local_optimization: the same first passes and two more on the inliers, each pass
// going on from the previous one's tensor (the refinement as it was before the candidates).
constexpr std::array<RefineStep, 5> kFixedSteps{
    {{2.0, false, 2.0, 30}, {1.5, false, 1.0, 30}, {1.0, true, 1.0, 30}, {1.0, true, 1.0, 30}, {1.0, true, 1.0, 30}}};
constexpr int kMaxStablePasses = 6;
// The candidates refined with local_optimization (RansacOptions).
constexpr std::size_t kCandidates = 8;

// Small deterministic generator (splitmix64), so results do not depend on the standard
// library's distributions.
struct SplitMix64 {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  std::size_t below(std::size_t n) { return static_cast<std::size_t>(next() % n); }
};

}  // namespace

Eigen::Vector3d TrifocalTensor::transfer(const Eigen::Vector3d& l2, const Eigen::Vector3d& l3) const {
  return {l2.dot(T[0] * l3), l2.dot(T[1] * l3), l2.dot(T[2] * l3)};
}

Eigen::Vector3d TrifocalTensor::transferTo2(const Eigen::Vector3d& l1, const Eigen::Vector3d& l3) const {
  // l2^T T_i l3 = (T_i l3) . l2, so the system is [l1]_x M l2 = 0 with rows of M = (T_i l3)^T.
  Eigen::Matrix3d M;
  for (int i = 0; i < 3; ++i) M.row(i) = (T[i] * l3).transpose();
  return adjugateTimes(M, l1);
}

Eigen::Vector3d TrifocalTensor::transferTo3(const Eigen::Vector3d& l1, const Eigen::Vector3d& l2) const {
  Eigen::Matrix3d M;
  for (int i = 0; i < 3; ++i) M.row(i) = l2.transpose() * T[i];
  return adjugateTimes(M, l1);
}

double TrifocalTensor::relationResidual(const Eigen::Vector3d& l1, const Eigen::Vector3d& l2,
                                        const Eigen::Vector3d& l3) const {
  const Eigen::Vector3d v = transfer(l2.normalized(), l3.normalized());
  const double n = v.norm();
  if (!(n > 0.0)) return std::numeric_limits<double>::infinity();
  return v.cross(l1.normalized()).norm() / n;
}

std::optional<TrifocalTensor> trifocalFromLines(std::span<const Eigen::Vector3d> l1,
                                                std::span<const Eigen::Vector3d> l2,
                                                std::span<const Eigen::Vector3d> l3) {
  const std::size_t n = l1.size();
  if (n < kTrifocalMinLines || l2.size() != n || l3.size() != n) return std::nullopt;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(std::hypot(l1[i].x(), l1[i].y()) > 0.0) || !(std::hypot(l2[i].x(), l2[i].y()) > 0.0) ||
        !(std::hypot(l3[i].x(), l3[i].y()) > 0.0)) {
      return std::nullopt;  // a line at infinity carries no image measurement
    }
  }
  const Normalization n1 = normalizationOf(n, [&](std::size_t i) -> const Eigen::Vector3d& { return l1[i]; });
  const Normalization n2 = normalizationOf(n, [&](std::size_t i) -> const Eigen::Vector3d& { return l2[i]; });
  const Normalization n3 = normalizationOf(n, [&](std::size_t i) -> const Eigen::Vector3d& { return l3[i]; });

  Eigen::Matrix<double, Eigen::Dynamic, 27> A(static_cast<Eigen::Index>(2 * n), 27);
  for (std::size_t i = 0; i < n; ++i) {
    Row27 r0;
    Row27 r1;
    tripletRows(n1.line(l1[i]), n2.line(l2[i]), n3.line(l3[i]), r0, r1);
    A.row(static_cast<Eigen::Index>(2 * i)) = r0;
    A.row(static_cast<Eigen::Index>(2 * i + 1)) = r1;
  }
  // With 13 lines A is 26 x 27; pad with a zero row so the SVD yields the full V.
  if (A.rows() < 27) {
    A.conservativeResize(27, Eigen::NoChange);
    A.row(26).setZero();
  }
  Eigen::JacobiSVD<Eigen::Matrix<double, Eigen::Dynamic, 27>> svd(A, Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  // A null space of dimension > 1 means the lines do not determine the tensor.
  if (!(sv(25) > 1e-10 * sv(0))) return std::nullopt;
  const Vector27 t = svd.matrixV().col(26);
  return denormalize(tensorFromVector(t), n1, n2, n3);
}

std::optional<TrifocalTensor> trifocalFromLines(std::span<const LineTriplet> triplets) {
  std::vector<Eigen::Vector3d> a(triplets.size());
  std::vector<Eigen::Vector3d> b(triplets.size());
  std::vector<Eigen::Vector3d> c(triplets.size());
  for (std::size_t i = 0; i < triplets.size(); ++i) {
    a[i] = triplets[i].l1;
    b[i] = triplets[i].l2;
    c[i] = triplets[i].l3;
  }
  return trifocalFromLines(a, b, c);
}

std::array<double, 3> transferErrors(const TrifocalTensor& T, const LineTriplet& t) {
  return {pointLineRms(T.transfer(t.l2, t.l3), t.a1, t.b1), pointLineRms(T.transferTo2(t.l1, t.l3), t.a2, t.b2),
          pointLineRms(T.transferTo3(t.l1, t.l2), t.a3, t.b3)};
}

double transferError(const TrifocalTensor& T, const LineTriplet& t) {
  const auto e = transferErrors(T, t);
  return median3(e[0], e[1], e[2]);
}

std::optional<RansacResult> ransacTrifocal(std::span<const LineTriplet> triplets, const RansacOptions& options) {
  if (!(options.threshold_px > 0.0) || !(options.focal_px > 0.0) || !std::isfinite(options.threshold())) {
    throw std::invalid_argument("RansacOptions: threshold_px = " + std::to_string(options.threshold_px) +
                                ", focal_px = " + std::to_string(options.focal_px) + ": both must be > 0");
  }
  const std::size_t n = triplets.size();
  if (n < kTrifocalMinLines) return std::nullopt;
  for (const LineTriplet& t : triplets) {
    if (!(std::hypot(t.l1.x(), t.l1.y()) > 0.0) || !(std::hypot(t.l2.x(), t.l2.y()) > 0.0) ||
        !(std::hypot(t.l3.x(), t.l3.y()) > 0.0)) {
      return std::nullopt;
    }
  }

  // One normalization from all triplets; hypotheses are estimated and scored in the normalized
  // frames, where view-k distances are scaled by nk.s.
  const Normalization nv[3] = {
      normalizationOf(n, [&](std::size_t i) -> const Eigen::Vector3d& { return triplets[i].l1; }),
      normalizationOf(n, [&](std::size_t i) -> const Eigen::Vector3d& { return triplets[i].l2; }),
      normalizationOf(n, [&](std::size_t i) -> const Eigen::Vector3d& { return triplets[i].l3; })};
  const double inv_s[3] = {1.0 / nv[0].s, 1.0 / nv[1].s, 1.0 / nv[2].s};
  std::vector<Row27> rows(2 * n);
  std::vector<NormalizedTriplet> m(n);
  Eigen::Matrix<double, Eigen::Dynamic, 27> inlier_rows(static_cast<Eigen::Index>(2 * n), 27);  // refit's rows
  for (std::size_t i = 0; i < n; ++i) {
    const LineTriplet& t = triplets[i];
    const Eigen::Vector3d* l[3] = {&t.l1, &t.l2, &t.l3};
    const Eigen::Vector2d* a[3] = {&t.a1, &t.a2, &t.a3};
    const Eigen::Vector2d* b[3] = {&t.b1, &t.b2, &t.b3};
    for (int k = 0; k < 3; ++k) {
      m[i].l[k] = nv[k].line(*l[k]);
      m[i].a[k] = nv[k].point(*a[k]);
      m[i].b[k] = nv[k].point(*b[k]);
    }
    tripletRows(m[i].l[0], m[i].l[1], m[i].l[2], rows[2 * i], rows[2 * i + 1]);
  }
  const double threshold = options.threshold();

  struct Score {
    bool valid = false;  // passed the every-view check
    std::size_t count = 0;
    double cost = std::numeric_limits<double>::infinity();
  };
  // A tensor that ignores one view (e.g. explains views 1 and 2 by a homography when they are
  // close) can pass the median test on wrong triplets; a real tensor explains every view, so a
  // hypothesis whose inliers mostly fail one view's transfer scores nothing.
  // `median` receives every triplet's median transfer error, which the refit of this
  // hypothesis then selects its inliers from.
  auto score = [&](const TrifocalTensor& Tn, bool check_views, std::vector<double>& median) {
    Score sc;
    sc.cost = 0.0;
    std::array<std::size_t, 3> per_view{0, 0, 0};
    for (std::size_t i = 0; i < n; ++i) {
      const auto e = errorsNormalized(Tn, m[i], inv_s);
      const double err = median3(e[0], e[1], e[2]);
      median[i] = err;
      if (err < threshold) {
        ++sc.count;
        sc.cost += err * err;
        for (int k = 0; k < 3; ++k) per_view[k] += e[k] < threshold ? 1 : 0;
      } else {
        sc.cost += threshold * threshold;
      }
    }
    sc.valid = true;
    for (int k = 0; k < 3; ++k) {
      if (2 * per_view[k] < sc.count) {
        if (check_views) return Score{};
        sc.valid = false;
      }
    }
    return sc;
  };
  auto better = [](const Score& x, const Score& y) {
    return x.count > y.count || (x.count == y.count && x.cost < y.cost);
  };
  // Least squares on the current inliers (normal equations of the stacked rows), the local
  // optimization that turns a rough minimal-sample hypothesis into a usable one. `median` holds
  // Tn's errors from score().
  auto refit = [&](const TrifocalTensor& Tn, const std::vector<double>& median,
                   double wide) -> std::optional<TrifocalTensor> {
    Eigen::Index used = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (median[i] < wide) {
        inlier_rows.row(2 * used) = rows[2 * i];
        inlier_rows.row(2 * used + 1) = rows[2 * i + 1];
        ++used;
      }
    }
    if (static_cast<std::size_t>(used) < kTrifocalMinLines) return std::nullopt;
    // Normal equations: the lower half by a symmetric rank update, mirrored.
    Eigen::Matrix<double, 27, 27> AtA = Eigen::Matrix<double, 27, 27>::Zero();
    AtA.selfadjointView<Eigen::Lower>().rankUpdate(inlier_rows.topRows(2 * used).transpose());
    AtA.triangularView<Eigen::StrictlyUpper>() = AtA.transpose();
    // The hypothesis is close to the least-squares solution, so it starts the inverse iteration.
    Vector27 start;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        for (int k = 0; k < 3; ++k) start(i * 9 + j * 3 + k) = Tn.T[i](j, k);
      }
    }
    return constrainToEpipoles(smallestEigenvector<27>(AtA, start), AtA);
  };

  // The nonlinear refinement (refineTransfer) by the passes of kRefineSteps from Tn (whose
  // errors are in `med`). It runs on the lines in their original units: in the normalized
  // frames the scales of the three views differ, and the loss would weigh their errors
  // differently from the score. The result replaces (Tn, sc, med) when it scores better.
  RefineScratch scratch;
  std::vector<std::size_t> use;
  std::vector<double> med_polish(n);
  std::vector<NormalizedTriplet> m0;
  if (options.refine) {
    m0.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const LineTriplet& t = triplets[i];
      m0[i].l[0] = t.l1;
      m0[i].l[1] = t.l2;
      m0[i].l[2] = t.l3;
      m0[i].a[0] = t.a1;
      m0[i].a[1] = t.a2;
      m0[i].a[2] = t.a3;
      m0[i].b[0] = t.b1;
      m0[i].b[1] = t.b2;
      m0[i].b[2] = t.b3;
    }
  }
  const double unit[3] = {1.0, 1.0, 1.0};
  // One pass: refine from Tn on the triplets whose errors (med_polish, those of the tensor the
  // pass starts from) are below st.wide thresholds; the result replaces (Tn, sc, med) when it
  // scores better. Returns false when the pass found no tensor.
  auto pass = [&](TrifocalTensor& T, const RefineStep& st, TrifocalTensor& Tn, Score& sc, std::vector<double>& med) {
    use.clear();
    for (std::size_t i = 0; i < n; ++i) {
      if (med_polish[i] < st.wide * threshold) use.push_back(i);
    }
    const auto refined = refineTransfer(T, m0, use, unit, st.c * threshold, st.best2, scratch, st.iterations);
    if (!refined) return false;
    T = *refined;
    const TrifocalTensor Tr = normalize(T, nv[0], nv[1], nv[2]);
    const Score sr = score(Tr, true, med_polish);
    if (better(sr, sc)) {
      sc = sr;
      Tn = Tr;
      med = med_polish;
    }
    return true;
  };
  auto polish = [&](TrifocalTensor& Tn, Score& sc, std::vector<double>& med, std::span<const RefineStep> steps) {
    med_polish = med;
    TrifocalTensor T = denormalize(Tn, nv[0], nv[1], nv[2]);
    for (const RefineStep& st : steps) {
      if (!pass(T, st, Tn, sc, med)) return;
    }
  };
  SplitMix64 rng{options.seed};
  std::array<std::size_t, kTrifocalMinLines> sample{};
  Eigen::Matrix<double, 27, 26> At;
  Score best;
  TrifocalTensor best_normalized{};
  std::vector<double> median(n);       // errors of the hypothesis being optimized
  std::vector<double> median_try(n);   // errors of its refit
  std::vector<double> median_best(n);  // errors of best_normalized
  int iterations = 0;
  int local_optimizations = 0;
  struct Candidate {
    Score score;
    TrifocalTensor tensor;
    std::vector<double> median;
  };
  std::vector<Candidate> pool;  // sorted, best first
  double needed = options.max_iterations;
  const double log_fail = std::log(1.0 - std::clamp(options.confidence, 0.0, 1.0 - 1e-12));

  while (iterations < options.max_iterations && (iterations < options.min_iterations || iterations < needed)) {
    ++iterations;
    for (std::size_t k = 0; k < kTrifocalMinLines; ++k) {
      bool fresh = false;
      while (!fresh) {
        sample[k] = rng.below(n);
        fresh = std::find(sample.begin(), sample.begin() + static_cast<std::ptrdiff_t>(k), sample[k]) ==
                sample.begin() + static_cast<std::ptrdiff_t>(k);
      }
    }
    for (std::size_t k = 0; k < kTrifocalMinLines; ++k) {
      At.col(static_cast<Eigen::Index>(2 * k)) = rows[2 * sample[k]].transpose();
      At.col(static_cast<Eigen::Index>(2 * k + 1)) = rows[2 * sample[k] + 1].transpose();
    }
    // The null vector of the 26 x 27 system is the last column of Q in A^T = Q R.
    Eigen::HouseholderQR<Eigen::Matrix<double, 27, 26>> qr(At);
    Vector27 e = Vector27::Zero();
    e(26) = 1.0;
    const Vector27 t = qr.householderQ() * e;
    TrifocalTensor Tn = tensorFromVector(t);
    // A minimal sample's linear tensor transfers poorly into views 2 and 3 even when all 13
    // lines are right, so it is judged without the every-view check and locally optimized
    // (LO-RANSAC) unless it is clearly worse than the best so far.
    Score sc = score(Tn, false, median);
    if (sc.count < kTrifocalMinLines || sc.count + kTrifocalMinLines < best.count) continue;
    // Local optimization: least squares on the inliers under a threshold shrinking from 3x to
    // 1x, since a minimal sample's tensor is too rough to find all inliers at 1x.
    for (const double factor : {3.0, 2.0, 1.0}) {
      const auto Tr = refit(Tn, median, factor * threshold);
      if (!Tr) break;
      const Score sr = score(*Tr, true, median_try);
      if (better(sr, sc) || !sc.valid) {
        Tn = *Tr;
        sc = sr;
        median.swap(median_try);
      } else if (sc.valid) {
        break;  // no gain at this threshold, none to expect at a tighter one
      }
    }
    if (!sc.valid) continue;
    // The candidates for the geometric refinement: the kCandidates best distinct hypotheses.
    if (options.refine && options.local_optimization) {
      const bool duplicate = std::any_of(pool.begin(), pool.end(), [&](const Candidate& c) {
        return c.score.count == sc.count && std::abs(c.score.cost - sc.cost) <= 1e-12 * (1.0 + c.score.cost);
      });
      if (!duplicate && (pool.size() < kCandidates || better(sc, pool.back().score))) {
        if (pool.size() == kCandidates) pool.pop_back();
        const auto at = std::find_if(pool.begin(), pool.end(), [&](const Candidate& c) { return better(sc, c.score); });
        pool.insert(at, Candidate{sc, Tn, median});
      }
    }
    if (!better(sc, best)) continue;
    best = sc;
    best_normalized = Tn;
    median_best = median;
    const double w = static_cast<double>(sc.count) / static_cast<double>(n);
    const double p_good = std::pow(w, static_cast<double>(kTrifocalMinLines));
    if (p_good >= 1.0 - 1e-15) {
      needed = 0.0;
    } else if (p_good > 0.0) {
      needed = log_fail / std::log(1.0 - p_good);
    }
  }
  if (best.count < kTrifocalMinLines) return std::nullopt;
  if (pool.empty()) pool.push_back(Candidate{best, best_normalized, median_best});

  // Each candidate's final estimate: linear least squares plus the epipolar constraint on its
  // inliers, kept when it does not lose any; then the geometric refinement (refineTransfer,
  // passes of kRefineSteps): the algebraic fits above weigh triplets by their line coordinates,
  // not by their image errors, and under noise keep a tensor that rejects many true triplets.
  // A refined tensor is kept only when it scores better. Then refine on the inliers and
  // collect them again until the set is stable (without local_optimization: kFixedSteps). The
  // best refined candidate wins.
  auto finish = [&](Candidate& c) {
    if (const auto final_fit = refit(c.tensor, c.median, threshold)) {
      Score sf = score(*final_fit, true, median_try);
      if (!better(c.score, sf)) {
        c.score = sf;
        c.tensor = *final_fit;
        c.median.swap(median_try);
      }
    }
    if (!options.refine) return;
    if (!options.local_optimization) {
      polish(c.tensor, c.score, c.median, kFixedSteps);
      return;
    }
    polish(c.tensor, c.score, c.median, kRefineSteps);
    for (int k = 0; k < kMaxStablePasses; ++k) {
      const std::vector<double> before = c.median;
      med_polish = c.median;
      TrifocalTensor T = denormalize(c.tensor, nv[0], nv[1], nv[2]);
      const Score was = c.score;
      if (!pass(T, kStablePass, c.tensor, c.score, c.median)) break;
      if (!better(c.score, was)) break;
      bool same = true;
      for (std::size_t i = 0; i < n && same; ++i) same = (before[i] < threshold) == (c.median[i] < threshold);
      if (same) break;
    }
  };
  if (!options.local_optimization || !options.refine) pool.assign(1, Candidate{best, best_normalized, median_best});
  for (Candidate& c : pool) {
    finish(c);
    ++local_optimizations;
  }
  const auto winner = std::min_element(
      pool.begin(), pool.end(), [&](const Candidate& x, const Candidate& y) { return better(x.score, y.score); });
  best = winner->score;
  best_normalized = winner->tensor;
  RansacResult result;
  result.tensor = denormalize(best_normalized, nv[0], nv[1], nv[2]);
  std::size_t count = 0;
  result.inliers.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (transferError(result.tensor, triplets[i]) < threshold) {
      result.inliers[i] = 1;
      ++count;
    }
  }
  if (count < kTrifocalMinLines) return std::nullopt;
  result.inlier_count = count;
  result.inlier_ratio = static_cast<double>(count) / static_cast<double>(n);
  result.iterations = iterations;
  result.local_optimizations = local_optimizations;
  return result;
}

}  // namespace linenav::matching
