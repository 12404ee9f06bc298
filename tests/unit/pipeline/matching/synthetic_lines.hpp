// SPDX-License-Identifier: MIT
// Random 3D segments seen by three pinhole cameras (normalized coordinates, K = I): the
// ground truth for the trifocal tests.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "linenav/pipeline/matching/trifocal.hpp"

namespace linenav::testing {

struct Camera {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // world -> camera
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  [[nodiscard]] Eigen::Vector3d toCamera(const Eigen::Vector3d& X) const { return R * X + t; }
};

struct Segment3 {
  Eigen::Vector3d A;
  Eigen::Vector3d B;
};

inline Eigen::Matrix3d rotationXYZ(double rx, double ry, double rz) {
  return (Eigen::AngleAxisd(rz, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(ry, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rx, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// Three cameras: the first at the origin, the others rotated by up to max_angle about each
// axis and displaced by up to max_shift along each axis.
inline std::array<Camera, 3> randomCameras(std::mt19937_64& rng, double max_angle, double max_shift) {
  std::uniform_real_distribution<double> ang(-max_angle, max_angle);
  std::uniform_real_distribution<double> sh(-max_shift, max_shift);
  std::array<Camera, 3> cams;
  for (int k = 1; k < 3; ++k) {
    cams[k].R = rotationXYZ(ang(rng), ang(rng), ang(rng));
    cams[k].t = Eigen::Vector3d(sh(rng), sh(rng), sh(rng));
  }
  return cams;
}

// The part of the normalized image plane a camera sees: |x| < half_width, |y| < half_height.
// The default is a 640x480 image at a focal length of about 460 px.
struct ViewBox {
  double half_width = 0.7;
  double half_height = 0.55;
  double min_length = 0.05;  // shorter segments in view 1 are not detected
};

// Projected endpoints of a 3D segment in one camera; false when behind it or out of view.
inline bool project(const Camera& c, const Segment3& s, Eigen::Vector2d& a, Eigen::Vector2d& b,
                    const ViewBox& box = {}) {
  const Eigen::Vector3d A = c.toCamera(s.A);
  const Eigen::Vector3d B = c.toCamera(s.B);
  if (A.z() < 0.2 || B.z() < 0.2) return false;
  a = A.head<2>() / A.z();
  b = B.head<2>() / B.z();
  return std::abs(a.x()) < box.half_width && std::abs(a.y()) < box.half_height && std::abs(b.x()) < box.half_width &&
         std::abs(b.y()) < box.half_height;
}

// The exact tensor of three cameras, P1 = [I | 0] (camera 0 must be the identity), P2 = [A | a4],
// P3 = [B | b4]: T_i = a_i b4^T - a4 b_i^T (Hartley and Zisserman, eq. 15.1), unit Frobenius norm.
inline matching::TrifocalTensor trueTensor(const std::array<Camera, 3>& cams) {
  matching::TrifocalTensor T;
  double norm2 = 0.0;
  for (int i = 0; i < 3; ++i) {
    T.T[i] = cams[1].R.col(i) * cams[2].t.transpose() - cams[1].t * cams[2].R.col(i).transpose();
    norm2 += T.T[i].squaredNorm();
  }
  for (auto& m : T.T) m /= std::sqrt(norm2);
  return T;
}

inline Eigen::Vector3d lineThrough(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector3d l = Eigen::Vector3d(a.x(), a.y(), 1.0).cross(Eigen::Vector3d(b.x(), b.y(), 1.0));
  return l / std::hypot(l.x(), l.y());
}

struct TripletTruth {
  matching::LineTriplet line;
  std::array<Eigen::Vector2d, 6> endpoints;  // a, b in views 1, 2, 3 (noiseless)
};

// `count` 3D segments visible in all three cameras, from `make_segment`, with endpoint noise
// of `noise` (normalized units) added independently in every view.
template <typename MakeSegment>
std::vector<TripletTruth> visibleTriplets(std::mt19937_64& rng, const std::array<Camera, 3>& cams, int count,
                                          double noise, MakeSegment make_segment, const ViewBox& box = {}) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<TripletTruth> out;
  int guard = 0;
  while (static_cast<int>(out.size()) < count && guard++ < 100000) {
    const Segment3 s = make_segment(rng);
    TripletTruth t;
    bool ok = true;
    for (int k = 0; k < 3 && ok; ++k) ok = project(cams[k], s, t.endpoints[2 * k], t.endpoints[2 * k + 1], box);
    if (!ok) continue;
    if ((t.endpoints[0] - t.endpoints[1]).norm() < box.min_length) continue;
    std::array<Eigen::Vector2d, 6> noisy = t.endpoints;
    for (auto& p : noisy) p += noise * Eigen::Vector2d(n(rng), n(rng));
    t.line.l1 = lineThrough(noisy[0], noisy[1]);
    t.line.l2 = lineThrough(noisy[2], noisy[3]);
    t.line.l3 = lineThrough(noisy[4], noisy[5]);
    t.line.a1 = noisy[0];
    t.line.b1 = noisy[1];
    t.line.a2 = noisy[2];
    t.line.b2 = noisy[3];
    t.line.a3 = noisy[4];
    t.line.b3 = noisy[5];
    out.push_back(t);
  }
  return out;
}

// Segments of random direction and length 0.5-3 m centred in a box 2-10 m ahead.
inline Segment3 randomSegment(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> depth(2.0, 10.0);
  std::uniform_real_distribution<double> len(0.5, 3.0);
  const double z = depth(rng);
  const Eigen::Vector3d c(u(rng) * 0.4 * z, u(rng) * 0.3 * z, z);
  const Eigen::Vector3d d = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
  const double h = 0.5 * len(rng);
  return {c - h * d, c + h * d};
}

}  // namespace linenav::testing
