// SPDX-License-Identifier: MIT
// The taught route's progress and heading per key image; see route.hpp.
#include "linenav/pipeline/map/route.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "linenav/core/types.hpp"

namespace linenav::map {

Route::Route(const Map& map, const matching::Match2Options& match) {
  if (map.empty()) throw std::invalid_argument("route: the map has no key images");
  const std::vector<KeyImage>& keys = map.keyImages();
  const bool arcs = std::all_of(keys.begin(), keys.end(), [](const KeyImage& k) { return k.arc_m.has_value(); });
  unit_ = arcs ? Unit::metres : Unit::seconds;
  progress_.reserve(keys.size());
  for (const KeyImage& k : keys) {
    const double p = arcs ? *k.arc_m : k.time_s;
    // Never backwards: a map whose times or arcs decrease is treated as standing still there.
    progress_.push_back(progress_.empty() ? p : std::max(p, progress_.back()));
  }
  for (double& p : progress_) p -= progress_.front();

  heading_from_poses_ = std::all_of(keys.begin(), keys.end(), [](const KeyImage& k) { return k.pose.has_value(); });
  heading_.assign(keys.size(), 0.0);
  if (heading_from_poses_) {
    for (std::size_t i = 1; i < keys.size(); ++i) {
      heading_[i] = heading_[i - 1] + core::wrapAngle(keys[i].pose->theta - keys[i - 1].pose->theta);
    }
    return;
  }
  matching::Matcher matcher(match);
  std::vector<matching::Match> matches;
  for (std::size_t i = 1; i < keys.size(); ++i) {
    matcher.match2(keys[i - 1].features, keys[i].features, matches);
    const std::optional<double> psi = rotationFromLines(keys[i - 1].features, keys[i].features, matches);
    heading_[i] = heading_[i - 1] + psi.value_or(0.0);
  }
}

std::optional<double> rotationFromLines(const features::Features& a, const features::Features& b,
                                        std::span<const matching::Match> matches, std::size_t min_lines) {
  // cos^2 theta >= 0.75: within 30 deg of vertical in the image.
  constexpr double kMinCos2 = 0.75;
  std::vector<double> psi;
  psi.reserve(matches.size());
  for (const matching::Match& m : matches) {
    const features::Segment& sa = a.segments.at(static_cast<std::size_t>(m.a));
    const features::Segment& sb = b.segments.at(static_cast<std::size_t>(m.b));
    const double ca = std::cos(sa.theta);
    const double cb = std::cos(sb.theta);
    if (ca * ca < kMinCos2 || cb * cb < kMinCos2) continue;
    psi.push_back(std::atan(sb.rho * cb) - std::atan(sa.rho * ca));
  }
  if (psi.size() < std::max<std::size_t>(min_lines, 1)) return std::nullopt;
  const auto mid = psi.begin() + static_cast<std::ptrdiff_t>(psi.size() / 2);
  std::nth_element(psi.begin(), mid, psi.end());
  return *mid;
}

std::optional<double> viewScale(const features::Features& a, const features::Features& b,
                                std::span<const matching::Match> matches, std::size_t min_lines, double quantile) {
  constexpr double kMaxSlope = 0.5;       // |sin| of the segment's angle to the image rows: 30 deg
  constexpr double kMinElevation = 0.08;  // tan of the elevation, about 40 px at f = 500
  const auto elevation = [](const features::Segment& s) {
    const double x = 0.5 * (s.an.x + s.bn.x);
    const double y = 0.5 * (s.an.y + s.bn.y);
    return y / std::sqrt(1.0 + x * x);
  };
  std::vector<double> ratio;
  ratio.reserve(matches.size());
  for (const matching::Match& m : matches) {
    const features::Segment& sa = a.segments.at(static_cast<std::size_t>(m.a));
    const features::Segment& sb = b.segments.at(static_cast<std::size_t>(m.b));
    if (std::abs(sa.direction.y) > kMaxSlope || std::abs(sb.direction.y) > kMaxSlope) continue;
    const double ea = elevation(sa);
    const double eb = elevation(sb);
    if (std::abs(ea) < kMinElevation || std::abs(eb) < kMinElevation || ea * eb <= 0.0) continue;
    ratio.push_back(eb / ea);
  }
  if (ratio.size() < std::max<std::size_t>(min_lines, 1)) return std::nullopt;
  // The median (ratio.size() / 2, as before the quantile was a parameter) or the nearest rank.
  const std::size_t rank =
      quantile == 0.5 ? ratio.size() / 2
                      : static_cast<std::size_t>(
                            std::lround(std::clamp(quantile, 0.0, 1.0) * static_cast<double>(ratio.size() - 1)));
  const auto mid = ratio.begin() + static_cast<std::ptrdiff_t>(rank);
  std::nth_element(ratio.begin(), mid, ratio.end());
  return *mid;
}

}  // namespace linenav::map
