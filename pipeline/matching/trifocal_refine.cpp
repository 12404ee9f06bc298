// SPDX-License-Identifier: MIT
// Levenberg-Marquardt refinement of a trifocal tensor on the geometric transfer error of its
// inliers (see trifocal_refine.hpp and the section comment below).
#include "linenav/pipeline/matching/trifocal_refine.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>

namespace linenav::matching::detail {

namespace {
// --- Nonlinear refinement (Levenberg-Marquardt on the geometric transfer error) -------------
//
// The tensor is parameterized by the cameras P2 = [A | a4] and P3 = [B | b4] with P1 = [I | 0]
// (24 numbers, 18 degrees of freedom; the damping takes care of the 6 gauge directions), so
// every iterate is a valid tensor T_i = a_i b4^T - a4 b_i^T (Hartley and Zisserman, eq. 15.1).
// The cost is the transfer error errorsNormalized scores with: in each view, the distances of
// the segment's two endpoints to the line transferred from the two other views, in that view's
// original units, under a Cauchy loss c^2 log(1 + e^2 / c^2) of the view's RMS distance e with
// c the inlier threshold. The loss is what makes a least-squares fit on line triplets work: the
// transfer into one view of a true triplet is ill-conditioned when its 3D line nearly contains
// the centres of the two other cameras (the score takes the median of the three views for the
// same reason), and such a view, or a wrong triplet near the threshold, then weighs little
// instead of pulling the tensor off.
using Params24 = Eigen::Matrix<double, 24, 1>;

// P2 and P3 of a valid tensor with P1 = [I | 0] (Hartley and Zisserman, Alg. 15.1): with unit
// epipoles e2 = e' and e3 = e'' (the common null vectors of the T_i's left and right null
// vectors), P2 = [[T_1 e3, T_2 e3, T_3 e3] | e2], P3 = [(e3 e3^T - I)[T_1^T e2, T_2^T e2, T_3^T e2] | e3].
// p holds P2's columns then P3's (column-major 3 x 4 each).
std::optional<Params24> camerasOf(const TrifocalTensor& T) {
  Eigen::Matrix3d U;
  Eigen::Matrix3d V;
  for (int i = 0; i < 3; ++i) {
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(T.T[i], Eigen::ComputeFullU | Eigen::ComputeFullV);
    U.row(i) = svd.matrixU().col(2).transpose();
    V.row(i) = svd.matrixV().col(2).transpose();
  }
  const Eigen::Vector3d e2 = Eigen::JacobiSVD<Eigen::Matrix3d>(U, Eigen::ComputeFullV).matrixV().col(2);
  const Eigen::Vector3d e3 = Eigen::JacobiSVD<Eigen::Matrix3d>(V, Eigen::ComputeFullV).matrixV().col(2);
  const Eigen::Matrix3d E3 = e3 * e3.transpose() - Eigen::Matrix3d::Identity();
  Params24 p;
  for (int i = 0; i < 3; ++i) {
    p.segment<3>(3 * i) = T.T[i] * e3;
    p.segment<3>(12 + 3 * i) = E3 * (T.T[i].transpose() * e2);
  }
  p.segment<3>(9) = e2;
  p.segment<3>(21) = e3;
  if (!p.allFinite()) return std::nullopt;
  return p;
}

// T_i(j, m) = P2(j, i) P3(m, 3) - P2(j, 3) P3(m, i), scaled to unit Frobenius norm; `norm`
// receives the norm before scaling.
TrifocalTensor tensorOfCameras(const Params24& p, double* norm = nullptr) {
  TrifocalTensor T;
  const Eigen::Vector3d a4 = p.segment<3>(9);
  const Eigen::Vector3d b4 = p.segment<3>(21);
  double norm2 = 0.0;
  for (int i = 0; i < 3; ++i) {
    T.T[i] = p.segment<3>(3 * i) * b4.transpose() - a4 * p.segment<3>(12 + 3 * i).transpose();
    norm2 += T.T[i].squaredNorm();
  }
  const double inv = norm2 > 0.0 ? 1.0 / std::sqrt(norm2) : 1.0;
  for (auto& m : T.T) m *= inv;
  if (norm) *norm = std::sqrt(norm2);
  return T;
}

// d t / d p for t = the 27 entries of T (index i * 9 + j * 3 + m) before normalization.
Eigen::Matrix<double, 27, 24> tensorJacobian(const Params24& p) {
  Eigen::Matrix<double, 27, 24> D = Eigen::Matrix<double, 27, 24>::Zero();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      for (int m = 0; m < 3; ++m) {
        const int t = i * 9 + j * 3 + m;
        D(t, 3 * i + j) = p(21 + m);       // d / d P2(j, i) = P3(m, 3)
        D(t, 21 + m) = p(3 * i + j);       // d / d P3(m, 3) = P2(j, i)
        D(t, 9 + j) = -p(12 + 3 * i + m);  // d / d P2(j, 3) = -P3(m, i)
        D(t, 12 + 3 * i + m) = -p(9 + j);  // d / d P3(m, i) = -P2(j, 3)
      }
    }
  }
  return D;
}

// Signed distance of (x, y) to the line w and its gradient in w; false for a line at infinity.
bool distanceGradient(const Eigen::Vector3d& w, const Eigen::Vector2d& x, double& d, Eigen::Vector3d& g) {
  const double n2 = w.x() * w.x() + w.y() * w.y();
  if (!(n2 > 1e-300)) return false;
  const double inv_n = 1.0 / std::sqrt(n2);
  const double s = w.x() * x.x() + w.y() * x.y() + w.z();
  d = s * inv_n;
  const double k = s * inv_n * inv_n * inv_n;
  g = {x.x() * inv_n - k * w.x(), x.y() * inv_n - k * w.y(), inv_n};
  return true;
}

// Gradient of adj(R) l1 . (the line's distance gradient) w.r.t. the rows r_i of R, from
// adj(R) l1 = l1_0 r1 x r2 + l1_1 r2 x r0 + l1_2 r0 x r1 (see adjugateTimes).
std::array<Eigen::Vector3d, 3> adjugateGradient(const Eigen::Matrix3d& R, const Eigen::Vector3d& l1,
                                                const Eigen::Vector3d& dw) {
  const Eigen::Vector3d r0 = R.row(0).transpose();
  const Eigen::Vector3d r1 = R.row(1).transpose();
  const Eigen::Vector3d r2 = R.row(2).transpose();
  const Eigen::Vector3d c0 = dw.cross(r0);
  const Eigen::Vector3d c1 = dw.cross(r1);
  const Eigen::Vector3d c2 = dw.cross(r2);
  return {l1.y() * c2 - l1.z() * c1, l1.z() * c0 - l1.x() * c2, l1.x() * c1 - l1.y() * c0};
}

// The three views' residuals of triplet t (normalized frames) for tensor T.
void transferResiduals(const TrifocalTensor& T, const NormalizedTriplet& t, const double inv_s[3],
                       std::array<ViewResidual, 3>& out) {
  const Eigen::Vector3d& l1 = t.l[0];
  const Eigen::Vector3d& l2 = t.l[1];
  const Eigen::Vector3d& l3 = t.l[2];
  Eigen::Matrix3d R;  // rows (T_i l3)^T
  Eigen::Matrix3d Q;  // rows (T_i^T l2)^T = l2^T T_i
  for (int i = 0; i < 3; ++i) {
    R.row(i) = (T.T[i] * l3).transpose();
    Q.row(i) = l2.transpose() * T.T[i];
  }
  const Eigen::Vector3d w[3] = {R * l2, adjugateTimes(R, l1), adjugateTimes(Q, l1)};
  for (int k = 0; k < 3; ++k) {
    ViewResidual& v = out[static_cast<std::size_t>(k)];
    v.ok = true;
    const Eigen::Vector2d* ends[2] = {&t.a[k], &t.b[k]};
    for (int e = 0; e < 2 && v.ok; ++e) {
      double d = 0.0;
      Eigen::Vector3d dw;
      if (!distanceGradient(w[k], *ends[e], d, dw)) {
        v.ok = false;
        break;
      }
      v.d[e] = d * inv_s[k];
      dw *= inv_s[k];
      Vector27& g = v.g[e];
      if (k == 0) {
        // w_i = l2^T T_i l3: d w_i / d T_i(j, m) = l2_j l3_m.
        for (int i = 0; i < 3; ++i) {
          for (int j = 0; j < 3; ++j) g.segment<3>(i * 9 + j * 3) = dw(i) * l2(j) * l3;
        }
      } else {
        const auto dr = adjugateGradient(k == 1 ? R : Q, l1, dw);
        for (int i = 0; i < 3; ++i) {
          for (int j = 0; j < 3; ++j) {
            // View 2: r_i(j) = sum_m T_i(j, m) l3_m; view 3: q_i(m) = sum_j l2_j T_i(j, m).
            g.segment<3>(i * 9 + j * 3) = k == 1 ? Eigen::Vector3d(dr[static_cast<std::size_t>(i)](j) * l3)
                                                 : Eigen::Vector3d(l2(j) * dr[static_cast<std::size_t>(i)]);
          }
        }
      }
    }
  }
}

// Robust cost of tensor T over the triplets `use` (see the section comment); views whose
// transfer is undefined or beyond `cap` scales count as at the cap, with no gradient.
class TransferCost {
 public:
  TransferCost(std::span<const NormalizedTriplet> m, std::span<const std::size_t> use, const double inv_s[3], double c,
               bool best2)
      : m_(m), use_(use), inv_s_{inv_s[0], inv_s[1], inv_s[2]}, c2_(c * c), best2_(best2) {}

  [[nodiscard]] double value(const TrifocalTensor& T) const {
    double cost = 0.0;
    for (const std::size_t i : use_) {
      const auto e = errorsNormalized(T, m_[i], inv_s_);
      double l[3];
      for (int k = 0; k < 3; ++k) l[k] = loss(std::isfinite(e[k]) ? e[k] * e[k] : kCap2 * c2_);
      cost += l[0] + l[1] + l[2];
      if (best2_) cost -= std::max({l[0], l[1], l[2]});
    }
    return cost;
  }

  // Gauss-Newton system of the cost in the tensor's entries, weights from the Cauchy loss
  // (iteratively reweighted least squares). Returns the cost at T.
  double normalEquations(const TrifocalTensor& T, RefineScratch& s, Eigen::Matrix<double, 27, 27>& H,
                         Vector27& g) const {
    s.J.resize(static_cast<Eigen::Index>(6 * use_.size()), 27);
    s.r.resize(static_cast<Eigen::Index>(6 * use_.size()));
    Eigen::Index rows = 0;
    double cost = 0.0;
    for (const std::size_t i : use_) {
      transferResiduals(T, m_[i], inv_s_, s.views);
      double e2s[3];
      for (int k = 0; k < 3; ++k) {
        const ViewResidual& v = s.views[static_cast<std::size_t>(k)];
        e2s[k] = v.ok ? std::min(0.5 * (v.d[0] * v.d[0] + v.d[1] * v.d[1]), kCap2 * c2_) : kCap2 * c2_;
      }
      const int worst = static_cast<int>(std::max_element(e2s, e2s + 3) - e2s);
      for (int k = 0; k < 3; ++k) {
        const ViewResidual& v = s.views[static_cast<std::size_t>(k)];
        const double e2 = e2s[k];
        if (best2_ && k == worst) continue;
        cost += loss(e2);
        if (!v.ok || e2 >= kCap2 * c2_) continue;
        const double sw = std::sqrt(weight(e2));
        for (int e = 0; e < 2; ++e) {
          s.J.row(rows) = sw * v.g[e].transpose();
          s.r(rows) = sw * v.d[e];
          ++rows;
        }
      }
    }
    H.setZero();
    H.selfadjointView<Eigen::Lower>().rankUpdate(s.J.topRows(rows).transpose());
    H.triangularView<Eigen::StrictlyUpper>() = H.transpose();
    g = s.J.topRows(rows).transpose() * s.r.head(rows);
    return cost;
  }

 private:
  static constexpr double kCap2 = 100.0;  // (10 c)^2: beyond, a view's error no longer matters
  [[nodiscard]] double loss(double e2) const {
    const double s = std::min(e2, kCap2 * c2_) / c2_;
    return c2_ * std::log1p(s);
  }
  [[nodiscard]] double weight(double e2) const {
    const double s = e2 / c2_;
    return 1.0 / (1.0 + s);
  }

  std::span<const NormalizedTriplet> m_;
  std::span<const std::size_t> use_;
  double inv_s_[3];
  double c2_;
  bool best2_;
};

}  // namespace

// Levenberg-Marquardt from Tn over the triplets `use`, at most max_iterations steps;
// std::nullopt when Tn has no cameras.
std::optional<TrifocalTensor> refineTransfer(const TrifocalTensor& Tn, std::span<const NormalizedTriplet> m,
                                             std::span<const std::size_t> use, const double inv_s[3], double c,
                                             bool best2, RefineScratch& scratch, int max_iterations) {
  std::optional<Params24> start = camerasOf(Tn);
  if (!start || use.size() < kTrifocalMinLines) return std::nullopt;
  Params24 p = *start;
  // Each camera to unit norm: the tensor is homogeneous in both, and this keeps the
  // parameters of similar size whatever the gauge drifts to.
  const auto balance = [](Params24& q) {
    q.head<12>().normalize();
    q.tail<12>().normalize();
  };
  balance(p);
  const TransferCost cost(m, use, inv_s, c, best2);
  double t_norm = 1.0;
  TrifocalTensor T = tensorOfCameras(p, &t_norm);
  Eigen::Matrix<double, 27, 27> Ht;
  Vector27 gt;
  double mu = -1.0;
  double nu = 2.0;
  for (int it = 0; it < max_iterations; ++it) {
    // The system in the unit tensor T's entries, then through T = t / |t| and d t / d p. The
    // residuals do not change with the tensor's scale, so their gradients in T are orthogonal
    // to T and d T / d t = (I - T T^T) / |t| reduces to 1 / |t| on them.
    const double f = cost.normalEquations(T, scratch, Ht, gt);
    const Eigen::Matrix<double, 27, 24> D = tensorJacobian(p) / t_norm;
    const Eigen::Matrix<double, 24, 24> H = D.transpose() * Ht * D;
    const Params24 g = D.transpose() * gt;
    if (mu < 0.0) mu = 1e-3 * H.diagonal().maxCoeff();
    bool accepted = false;
    while (!accepted) {
      Eigen::Matrix<double, 24, 24> A = H;
      A.diagonal().array() += mu;
      const Params24 step = A.ldlt().solve(-g);
      if (!step.allFinite()) return T;
      Params24 q = p + step;
      balance(q);
      double q_norm = 1.0;
      const TrifocalTensor Tq = tensorOfCameras(q, &q_norm);
      const double fq = cost.value(Tq);
      // Gain ratio of the actual to the predicted decrease (Nielsen's damping update).
      const double predicted = -step.dot(g) - 0.5 * step.dot(H * step);
      const double rho = predicted > 0.0 ? (f - fq) / predicted : -1.0;
      if (fq < f && rho > 0.0) {
        p = q;
        T = Tq;
        t_norm = q_norm;
        mu *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3));
        nu = 2.0;
        accepted = true;
        if (f - fq < 1e-6 * f) return T;  // converged
      } else {
        mu *= nu;
        nu *= 2.0;
        if (nu > 1e6) return T;  // no step decreases the cost: at a minimum
      }
    }
  }
  return T;
}

}  // namespace linenav::matching::detail
