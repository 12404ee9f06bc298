// SPDX-License-Identifier: MIT
// A synthetic corridor with known 3D edges, rendered into any camera: the image-level ground
// truth for line matching (tests) and the 640x480 input of the vision benchmarks.
//
// Walls, floor, ceiling and an end wall are textured planes; each texture is a mid-grey
// background with mild smooth noise and non-overlapping rectangles of other grey levels
// (doors, posters, mats). Every rectangle edge and every plane border is a known 3D segment.
// A plane is drawn with warpPerspective of its texture through the plane-to-image homography.
// A detected segment is labelled with the 3D edges it lies on (both endpoints within 2.5 px of
// the edge's projected line, and at least half of it over the projected edge).
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "linenav/core/types.hpp"
#include "linenav/pipeline/features/features.hpp"

namespace linenav::testing {

struct CameraPose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // world -> camera
  Eigen::Vector3d C = Eigen::Vector3d::Zero();      // centre in the world
  [[nodiscard]] Eigen::Vector3d toCamera(const Eigen::Vector3d& X) const { return R * (X - C); }
};

// Camera frame convention: x right, y down, z forward. `forward` metres along z, turned by
// `yaw` radians about the vertical (y) axis, shifted `lateral` metres along x.
inline CameraPose robotPose(double forward, double yaw, double lateral = 0.0) {
  CameraPose p;
  p.C = Eigen::Vector3d(lateral, 0.0, forward);
  p.R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()).toRotationMatrix().transpose();
  return p;
}

inline core::Intrinsics corridorIntrinsics() {
  core::Intrinsics K;
  K.width = 640;
  K.height = 480;
  K.fx = K.fy = 500.0;
  K.cx = 319.5;
  K.cy = 239.5;
  return K;
}

struct TexturedPlane {
  Eigen::Vector3d O;  // world position of texture pixel (0, 0)
  Eigen::Vector3d U;  // unit, texture +x
  Eigen::Vector3d V;  // unit, texture +y
  double ppm = 200.0;  // texture pixels per metre
  cv::Mat texture;
};

struct Edge3 {
  Eigen::Vector3d A;
  Eigen::Vector3d B;
};

struct SyntheticScene {
  std::vector<TexturedPlane> planes;  // drawn in order
  std::vector<Edge3> edges;
};

namespace detail {

inline void addPlane(SyntheticScene& scene, std::mt19937_64& rng, const Eigen::Vector3d& O, const Eigen::Vector3d& U,
                     const Eigen::Vector3d& V, double width_m, double height_m, int rects, int background) {
  TexturedPlane p;
  p.O = O;
  p.U = U;
  p.V = V;
  const int w = static_cast<int>(width_m * p.ppm);
  const int h = static_cast<int>(height_m * p.ppm);
  // Smooth low-amplitude noise: random values on a coarse grid, upsampled.
  cv::Mat coarse(std::max(2, h / 40), std::max(2, w / 40), CV_32F);
  std::uniform_real_distribution<float> n(-6.0F, 6.0F);
  for (int y = 0; y < coarse.rows; ++y) {
    for (int x = 0; x < coarse.cols; ++x) coarse.at<float>(y, x) = n(rng);
  }
  cv::Mat noise;
  cv::resize(coarse, noise, cv::Size(w, h), 0, 0, cv::INTER_CUBIC);
  cv::Mat tex(h, w, CV_32F, cv::Scalar(background));
  tex += noise;

  auto to3d = [&](double u, double v) { return O + U * (u / p.ppm) + V * (v / p.ppm); };
  // Plane border.
  scene.edges.push_back({to3d(0, 0), to3d(w, 0)});
  scene.edges.push_back({to3d(w, 0), to3d(w, h)});
  scene.edges.push_back({to3d(w, h), to3d(0, h)});
  scene.edges.push_back({to3d(0, h), to3d(0, 0)});

  std::vector<cv::Rect> placed;
  std::uniform_real_distribution<double> size(0.15, 0.9);
  std::uniform_real_distribution<double> pos(0.0, 1.0);
  std::uniform_int_distribution<int> grey(20, 235);
  int attempts = 0;
  while (static_cast<int>(placed.size()) < rects && attempts++ < rects * 50) {
    const int rw = static_cast<int>(size(rng) * p.ppm * (pos(rng) < 0.3 ? 2.0 : 1.0));
    const int rh = static_cast<int>(size(rng) * p.ppm * (pos(rng) < 0.3 ? 2.0 : 1.0));
    if (rw + 8 >= w || rh + 8 >= h) continue;
    const cv::Rect r(4 + static_cast<int>(pos(rng) * (w - rw - 8)), 4 + static_cast<int>(pos(rng) * (h - rh - 8)), rw,
                     rh);
    // Keep a margin between rectangles so edges of different rectangles stay apart.
    const cv::Rect grown(r.x - 12, r.y - 12, r.width + 24, r.height + 24);
    if (std::any_of(placed.begin(), placed.end(), [&](const cv::Rect& q) { return (q & grown).area() > 0; })) continue;
    int g = grey(rng);
    if (std::abs(g - background) < 35) g = background + (g < background ? -45 : 45);
    tex(r) += cv::Scalar(g - background);
    placed.push_back(r);
    const double x0 = r.x;
    const double y0 = r.y;
    const double x1 = r.x + r.width;
    const double y1 = r.y + r.height;
    scene.edges.push_back({to3d(x0, y0), to3d(x1, y0)});
    scene.edges.push_back({to3d(x1, y0), to3d(x1, y1)});
    scene.edges.push_back({to3d(x1, y1), to3d(x0, y1)});
    scene.edges.push_back({to3d(x0, y1), to3d(x0, y0)});
  }
  tex.convertTo(p.texture, CV_8U);
  scene.planes.push_back(std::move(p));
}

}  // namespace detail

// Corridor 2 m wide, floor 1 m below the camera, ceiling 1.5 m above, from z = 1.5 m to an end
// wall at z = 12 m. `rects_per_wall` tunes the number of lines (about 300 detected at 40).
inline SyntheticScene makeCorridor(std::uint64_t seed, int rects_per_wall = 40) {
  std::mt19937_64 rng(seed);
  SyntheticScene s;
  const double z0 = 1.5;
  const double z1 = 12.0;
  const double length = z1 - z0;
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX();
  const Eigen::Vector3d Y = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d Z = Eigen::Vector3d::UnitZ();
  detail::addPlane(s, rng, Eigen::Vector3d(-1.0, -1.5, z1), X, Y, 2.0, 2.5, rects_per_wall / 8, 120);  // end wall
  detail::addPlane(s, rng, Eigen::Vector3d(-1.0, 1.0, z0), X, Z, 2.0, length, rects_per_wall / 2, 90);  // floor
  detail::addPlane(s, rng, Eigen::Vector3d(-1.0, -1.5, z0), X, Z, 2.0, length, rects_per_wall / 4, 200);  // ceiling
  detail::addPlane(s, rng, Eigen::Vector3d(-1.0, -1.5, z0), Z, Y, length, 2.5, rects_per_wall, 150);  // left wall
  detail::addPlane(s, rng, Eigen::Vector3d(1.0, -1.5, z0), Z, Y, length, 2.5, rects_per_wall, 165);  // right wall
  return s;
}

inline cv::Mat render(const SyntheticScene& scene, const CameraPose& cam, const core::Intrinsics& K, double noise_sigma,
                      std::uint64_t noise_seed) {
  cv::Mat img(K.height, K.width, CV_8U, cv::Scalar(0));
  Eigen::Matrix3d Km;
  Km << K.fx, 0.0, K.cx, 0.0, K.fy, K.cy, 0.0, 0.0, 1.0;
  for (const TexturedPlane& p : scene.planes) {
    Eigen::Matrix3d M;
    M.col(0) = cam.R * p.U / p.ppm;
    M.col(1) = cam.R * p.V / p.ppm;
    M.col(2) = cam.toCamera(p.O);
    const Eigen::Matrix3d H = Km * M;
    cv::Mat Hcv(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) Hcv.at<double>(r, c) = H(r, c);
    }
    cv::warpPerspective(p.texture, img, Hcv, img.size(), cv::INTER_LINEAR, cv::BORDER_TRANSPARENT);
  }
  if (noise_sigma > 0.0) {
    cv::Mat noise(img.size(), CV_16S);
    cv::setRNGSeed(static_cast<int>(noise_seed));
    cv::randn(noise, 0.0, noise_sigma);
    cv::Mat wide;
    img.convertTo(wide, CV_16S);
    wide += noise;
    wide.convertTo(img, CV_8U);
  }
  return img;
}

// For each segment of `f`, the indices of the scene edges it images (empty when none).
inline std::vector<std::vector<int>> labelSegments(const SyntheticScene& scene, const CameraPose& cam,
                                                   const core::Intrinsics& K, const features::Features& f,
                                                   double tolerance_px = 2.5) {
  struct Projected {
    Eigen::Vector2d a, b;
    bool ok;
  };
  std::vector<Projected> proj;
  proj.reserve(scene.edges.size());
  for (const Edge3& e : scene.edges) {
    Eigen::Vector3d A = cam.toCamera(e.A);
    Eigen::Vector3d B = cam.toCamera(e.B);
    // Clip to the half-space in front of the camera.
    constexpr double kNear = 0.05;
    if (A.z() < kNear && B.z() < kNear) {
      proj.push_back({Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(), false});
      continue;
    }
    if (A.z() < kNear) A = A + (B - A) * ((kNear - A.z()) / (B.z() - A.z()));
    if (B.z() < kNear) B = B + (A - B) * ((kNear - B.z()) / (A.z() - B.z()));
    auto px = [&](const Eigen::Vector3d& X) { return Eigen::Vector2d(K.fx * X.x() / X.z() + K.cx, K.fy * X.y() / X.z() + K.cy); };
    proj.push_back({px(A), px(B), true});
  }
  std::vector<std::vector<int>> labels(f.size());
  for (std::size_t i = 0; i < f.size(); ++i) {
    const Eigen::Vector2d p(f.segments[i].a.x, f.segments[i].a.y);
    const Eigen::Vector2d q(f.segments[i].b.x, f.segments[i].b.y);
    const double len = (q - p).norm();
    for (std::size_t e = 0; e < proj.size(); ++e) {
      if (!proj[e].ok) continue;
      const Eigen::Vector2d d = proj[e].b - proj[e].a;
      const double L = d.norm();
      if (L < 1.0) continue;
      const Eigen::Vector2d u = d / L;
      const Eigen::Vector2d n(-u.y(), u.x());
      if (std::abs((p - proj[e].a).dot(n)) > tolerance_px || std::abs((q - proj[e].a).dot(n)) > tolerance_px) continue;
      const double t0 = (p - proj[e].a).dot(u);
      const double t1 = (q - proj[e].a).dot(u);
      const double overlap = std::min(L, std::max(t0, t1)) - std::max(0.0, std::min(t0, t1));
      if (overlap >= 0.5 * len) labels[i].push_back(static_cast<int>(e));
    }
  }
  return labels;
}

inline bool sameEdge(const std::vector<int>& x, const std::vector<int>& y) {
  for (int a : x) {
    if (std::find(y.begin(), y.end(), a) != y.end()) return true;
  }
  return false;
}

}  // namespace linenav::testing
