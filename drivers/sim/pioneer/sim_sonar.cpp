// SPDX-License-Identifier: MIT
// The simulated sonar's echo model and firing order; see sim_sonar.hpp.
#include "linenav/drivers/sim/pioneer/sim_sonar.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace linenav::sim {

namespace {

using Vec = Eigen::Vector2d;

double cross(const Vec& a, const Vec& b) noexcept {
  return a.x() * b.y() - a.y() * b.x();
}

// Distance along the ray s + r u (|u| = 1) to segment a-b, or nullopt when it misses.
std::optional<double> rayHit(const Vec& s, const Vec& u, const Vec& a, const Vec& b) noexcept {
  const Vec ab = b - a;
  const double den = cross(u, ab);
  if (std::abs(den) < 1e-12) return std::nullopt;  // parallel: no echo along this ray
  const Vec as = a - s;
  const double r = cross(as, ab) / den;
  const double t = cross(as, u) / den;
  if (r <= 0.0 || t < 0.0 || t > 1.0) return std::nullopt;
  return r;
}

bool isDiffuse(const Segment2& seg) noexcept {
  return seg.what.rfind("person", 0) == 0;
}

}  // namespace

SonarModel::SonarModel(const pioneer::ModelParams& model, SonarModelParams params)
    : transducers_(model.sonar),
      params_(params),
      half_cone_(model.sonar_cone_rad / 2.0),
      max_range_(model.sonar_max_range_m),
      front_count_(
          static_cast<std::size_t>(std::clamp(model.sonar_front_count, 0, static_cast<int>(model.sonar.size())))) {
  if (!(half_cone_ > 0.0 && half_cone_ < std::numbers::pi / 2)) {
    throw std::invalid_argument("sonar model: cone width must be in (0, 180) deg");
  }
  if (!(max_range_ > params_.min_range && params_.min_range >= 0.0)) {
    throw std::invalid_argument("sonar model: need 0 <= min_range < max range");
  }
  if (!(params_.specular_angle >= 0.0 && params_.specular_angle <= std::numbers::pi / 2)) {
    throw std::invalid_argument("sonar model: specular_angle must be in [0, 90] deg");
  }
  if (!(params_.noise_sd >= 0.0 && params_.noise_rel >= 0.0)) {
    throw std::invalid_argument("sonar model: noise must be >= 0");
  }
  if (!(params_.miss_probability >= 0.0 && params_.miss_probability <= 1.0)) {
    throw std::invalid_argument("sonar model: miss_probability must be in [0, 1]");
  }
  if (params_.fire_period <= core::Duration::zero()) {
    throw std::invalid_argument("sonar model: fire_period must be > 0");
  }
}

std::optional<double> SonarModel::echo(std::size_t i, const core::Pose2& pose,
                                       std::span<const Segment2> obstacles) const {
  if (i >= transducers_.size()) return std::nullopt;
  const pioneer::SonarTransducer& tr = transducers_[i];
  const double c = std::cos(pose.theta);
  const double sn = std::sin(pose.theta);
  const Vec s(pose.x + c * tr.x - sn * tr.y, pose.y + sn * tr.x + c * tr.y);
  const double axis = pose.theta + tr.heading;
  const auto inCone = [&](const Vec& p) {
    const Vec d = p - s;
    return std::abs(core::wrapAngle(std::atan2(d.y(), d.x()) - axis)) <= half_cone_;
  };
  const double cos_specular = std::cos(params_.specular_angle);
  double best = std::numeric_limits<double>::infinity();
  for (const Segment2& seg : obstacles) {
    const Vec ab = seg.b - seg.a;
    const double len = ab.norm();
    if (len < 1e-9) continue;
    const Vec n(-ab.y() / len, ab.x() / len);
    const bool diffuse = isDiffuse(seg);
    // The perpendicular: the strongest echo a flat surface gives.
    const double t = (s - seg.a).dot(ab) / (len * len);
    if (t >= 0.0 && t <= 1.0) {
      const Vec foot = seg.a + t * ab;
      const double d = (foot - s).norm();
      if (d > 1e-9 && inCone(foot)) best = std::min(best, d);
    }
    // The cone's edges: the rays nearest the normal when the normal lies outside the cone.
    for (const double edge : {axis - half_cone_, axis + half_cone_}) {
      const Vec u(std::cos(edge), std::sin(edge));
      if (const auto r = rayHit(s, u, seg.a, seg.b)) {
        if (diffuse || std::abs(u.dot(n)) >= cos_specular) best = std::min(best, *r);
      }
    }
    // Ends of the segment: corners and edges scatter in every direction.
    for (const Vec* p : {&seg.a, &seg.b}) {
      if (inCone(*p)) best = std::min(best, (*p - s).norm());
    }
  }
  if (!(best < max_range_)) return std::nullopt;
  return best;
}

double SonarModel::measure(std::size_t i, const core::Pose2& pose, std::span<const Segment2> obstacles,
                           std::mt19937& rng) const {
  const std::optional<double> r = echo(i, pose, obstacles);
  if (!r) return max_range_;
  if (params_.miss_probability > 0.0 &&
      std::uniform_real_distribution<double>(0.0, 1.0)(rng) < params_.miss_probability) {
    return max_range_;
  }
  double m = *r;
  const double sd = params_.noise_sd + params_.noise_rel * m;
  if (sd > 0.0) m += std::normal_distribution<double>(0.0, sd)(rng);
  m = std::clamp(m, params_.min_range, max_range_ - 0.001);
  return std::round(m * 1000.0) / 1000.0;
}

SonarModel::Firing SonarModel::fireNext() noexcept {
  Firing f;
  const std::size_t rear_count = transducers_.size() - front_count_;
  if (front_count_ > 0) {
    f.index[f.count++] = next_front_;
    next_front_ = (next_front_ + 1) % front_count_;
  }
  if (rear_count > 0) {
    f.index[f.count++] = front_count_ + next_rear_;
    next_rear_ = (next_rear_ + 1) % rear_count;
  }
  return f;
}

}  // namespace linenav::sim
