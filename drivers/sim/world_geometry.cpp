// SPDX-License-Identifier: MIT
// The geometry the simulation asks of a scene: the centre-line path and its projection, the
// robot's footprint, a box's outline, collisions and clearance (world.hpp).
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "linenav/drivers/sim/world.hpp"

namespace linenav::sim {

namespace {

double segmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

// Distance between segments ab and cd: 0 when they cross or touch.
double segmentsDistance(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                        const Eigen::Vector2d& d) {
  auto cross = [](const Eigen::Vector2d& u, const Eigen::Vector2d& v) { return u.x() * v.y() - u.y() * v.x(); };
  const double d1 = cross(b - a, c - a);
  const double d2 = cross(b - a, d - a);
  const double d3 = cross(d - c, a - c);
  const double d4 = cross(d - c, b - c);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return 0.0;
  return std::min(
      {segmentDistance(a, c, d), segmentDistance(b, c, d), segmentDistance(c, a, b), segmentDistance(d, a, b)});
}

// Distance from a convex counter-clockwise polygon (its outline and inside) to segment ab.
double polygonSegmentDistance(const std::array<Eigen::Vector2d, 4>& poly, const Eigen::Vector2d& a,
                              const Eigen::Vector2d& b) {
  auto inside = [&](const Eigen::Vector2d& p) {
    for (std::size_t i = 0; i < poly.size(); ++i) {
      const Eigen::Vector2d e = poly[(i + 1) % poly.size()] - poly[i];
      const Eigen::Vector2d q = p - poly[i];
      if (e.x() * q.y() - e.y() * q.x() < 0) return false;
    }
    return true;
  };
  if (inside(a) || inside(b)) return 0.0;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < poly.size(); ++i) {
    best = std::min(best, segmentsDistance(poly[i], poly[(i + 1) % poly.size()], a, b));
  }
  return best;
}

}  // namespace

Path::Path(std::vector<Eigen::Vector2d> waypoints) : points_(std::move(waypoints)) {
  cumulative_.reserve(points_.size());
  double s = 0.0;
  for (std::size_t i = 0; i < points_.size(); ++i) {
    if (i > 0) s += (points_[i] - points_[i - 1]).norm();
    cumulative_.push_back(s);
  }
  for (std::size_t i = 1; i + 1 < points_.size(); ++i) {
    const Eigen::Vector2d d0 = (points_[i] - points_[i - 1]).normalized();
    const Eigen::Vector2d d1 = (points_[i + 1] - points_[i]).normalized();
    const double turn = std::atan2(d0.x() * d1.y() - d0.y() * d1.x(), d0.dot(d1));
    if (std::abs(turn) > 20.0 * std::numbers::pi / 180.0) corners_.push_back(cumulative_[i]);
  }
}

Path::Projection Path::project(const Eigen::Vector2d& p) const {
  Projection best;
  double best_d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < points_.size(); ++i) {
    const Eigen::Vector2d a = points_[i];
    const Eigen::Vector2d ab = points_[i + 1] - a;
    const double len = ab.norm();
    const double t = std::clamp((p - a).dot(ab) / (len * len), 0.0, 1.0);
    const Eigen::Vector2d c = a + t * ab;
    const double dist = (p - c).norm();
    if (dist < best_d) {
      best_d = dist;
      const Eigen::Vector2d dir = ab / len;
      best.closest = c;
      best.along = cumulative_[i] + t * len;
      best.heading = std::atan2(dir.y(), dir.x());
      const Eigen::Vector2d r = p - c;
      best.lateral = dir.x() * r.y() - dir.y() * r.x();
    }
  }
  return best;
}

Eigen::Vector2d Path::pointAt(double along) const {
  if (points_.empty()) return {0, 0};
  if (along <= 0) return points_.front();
  for (std::size_t i = 0; i + 1 < points_.size(); ++i) {
    if (along <= cumulative_[i + 1]) {
      const double len = cumulative_[i + 1] - cumulative_[i];
      const double t = len > 0 ? (along - cumulative_[i]) / len : 0.0;
      return points_[i] + t * (points_[i + 1] - points_[i]);
    }
  }
  return points_.back();
}

double Path::distanceToCorner(double along) const {
  double best = std::numeric_limits<double>::infinity();
  for (double c : corners_) best = std::min(best, std::abs(c - along));
  return best;
}

core::Pose2 Path::start() const {
  if (points_.size() < 2) return {};
  const Eigen::Vector2d d = points_[1] - points_[0];
  return {points_[0].x(), points_[0].y(), std::atan2(d.y(), d.x())};
}

std::array<Eigen::Vector2d, 4> Footprint::corners(const core::Pose2& pose) const {
  const double c = std::cos(pose.theta);
  const double s = std::sin(pose.theta);
  auto at = [&](double x, double y) { return Eigen::Vector2d(pose.x + c * x - s * y, pose.y + s * x + c * y); };
  return {at(-rear, -half_width), at(front, -half_width), at(front, half_width), at(-rear, half_width)};
}

Eigen::Vector2d boxPoint(const BoxDesc& box, double dx, double dy) {
  const double c = std::cos(box.yaw);
  const double s = std::sin(box.yaw);
  return {box.center.x() + c * dx - s * dy, box.center.y() + s * dx + c * dy};
}

std::vector<Segment2> boxSegments(const BoxDesc& box) {
  auto corner = [&](double dx, double dy) { return boxPoint(box, dx, dy); };
  const double hx = box.size.x() / 2;
  const double hy = box.size.y() / 2;
  const Eigen::Vector2d q[4] = {corner(-hx, -hy), corner(hx, -hy), corner(hx, hy), corner(-hx, hy)};
  std::vector<Segment2> out;
  out.reserve(4);
  for (int i = 0; i < 4; ++i) out.push_back({q[i], q[(i + 1) % 4], box.kind + " " + box.id});
  return out;
}

std::optional<Collision> checkCollision(const Scene& scene, const core::Pose2& pose, const Footprint& footprint,
                                        const std::vector<Segment2>& extra) {
  const std::array<Eigen::Vector2d, 4> poly = footprint.corners(pose);
  // A solid farther from the rotation centre than the farthest corner cannot touch.
  const double reach =
      std::max(std::hypot(footprint.front, footprint.half_width), std::hypot(footprint.rear, footprint.half_width));
  const Eigen::Vector2d centre(pose.x, pose.y);
  for (const std::vector<Segment2>* list : {&scene.obstacles, &extra}) {
    for (const Segment2& s : *list) {
      if (segmentDistance(centre, s.a, s.b) > reach) continue;
      if (polygonSegmentDistance(poly, s.a, s.b) <= 0.0) return Collision{s.what, 0.0};
    }
  }
  return std::nullopt;
}

double clearance(const Scene& scene, const core::Pose2& pose, const Footprint& footprint,
                 const std::vector<Segment2>& extra) {
  const std::array<Eigen::Vector2d, 4> poly = footprint.corners(pose);
  double best = std::numeric_limits<double>::infinity();
  for (const std::vector<Segment2>* list : {&scene.obstacles, &extra}) {
    for (const Segment2& s : *list) best = std::min(best, polygonSegmentDistance(poly, s.a, s.b));
  }
  return best;
}

double clearance(const Scene& scene, const Eigen::Vector2d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const Segment2& s : scene.obstacles) best = std::min(best, segmentDistance(p, s.a, s.b));
  return best;
}

std::optional<Collision> checkCollision(const Scene& scene, const core::Pose2& pose, std::optional<double> radius) {
  const double r = radius.value_or(scene.robot_radius);
  const Eigen::Vector2d p(pose.x, pose.y);
  std::optional<Collision> hit;
  for (const Segment2& s : scene.obstacles) {
    const double d = segmentDistance(p, s.a, s.b);
    if (d < r && (!hit || d < hit->distance)) hit = Collision{s.what, d};
  }
  return hit;
}

}  // namespace linenav::sim
