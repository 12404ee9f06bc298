// SPDX-License-Identifier: MIT
// What the map says about the taught route beyond its images: how far along it each key
// image lies, and which way the robot turned between key images. The repeat uses it to slow
// down before the end (by the taught distance left, not by how many key images are left)
// and to give a loss bridge the taught turn's direction (navigator.hpp).
//
// Progress: KeyImage::arc_m (the teach odometry integrated over every frame) when every key
// image has it, else KeyImage::time_s (the capture time). Both grow along the route; a teach
// that slowed down or stopped adds time, not distance.
//
// Heading: the key images' pose theta (teach odometry) when every key image has a pose, else
// the rotation between consecutive key images measured on their matched lines
// (rotationFromLines), summed. > 0 turns left, as omega.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "linenav/pipeline/features/features.hpp"
#include "linenav/pipeline/map/map.hpp"
#include "linenav/pipeline/matching/match.hpp"

namespace linenav::map {

class Route {
 public:
  enum class Unit : std::uint8_t { metres, seconds };

  // Throws std::invalid_argument for an empty map. `match` is used only when a key image has
  // no pose (the turn then comes from the lines).
  explicit Route(const Map& map, const matching::Match2Options& match = {});

  [[nodiscard]] Unit unit() const noexcept { return unit_; }
  [[nodiscard]] bool headingFromPoses() const noexcept { return heading_from_poses_; }
  [[nodiscard]] int last() const noexcept { return static_cast<int>(progress_.size()) - 1; }
  // False when the map tells nothing of distance or time (every key image at progress 0,
  // e.g. a map assembled without capture times): then only the key image order is known.
  [[nodiscard]] bool known() const noexcept { return progress_.back() > 0.0; }
  // Along the route from key image 0, in unit().
  [[nodiscard]] double progress(int k) const { return progress_.at(static_cast<std::size_t>(k)); }
  // From key image k to the last one, in unit().
  [[nodiscard]] double remaining(int k) const { return progress_.back() - progress(k); }
  // Taught heading change from key image `from` to key image `to` (rad, > 0 left).
  [[nodiscard]] double turn(int from, int to) const {
    return heading_.at(static_cast<std::size_t>(to)) - heading_.at(static_cast<std::size_t>(from));
  }

 private:
  Unit unit_ = Unit::seconds;
  bool heading_from_poses_ = false;
  std::vector<double> progress_;
  std::vector<double> heading_;  // unwrapped, key image 0 = 0
};

// The rotation about the vertical axis from view a to view b (rad, > 0: b is turned left of
// a) from their two-view matches: the median of atan(X_b) - atan(X_a) over the matched
// lines within 30 deg of vertical, X = rho cos theta (eq. 9), where a rotation psi moves a
// vertical line's abscissa by atan(X) -> atan(X) + psi and a translation only by parallax.
// nullopt with fewer than min_lines such lines.
[[nodiscard]] std::optional<double> rotationFromLines(const features::Features& a, const features::Features& b,
                                                      std::span<const matching::Match> matches,
                                                      std::size_t min_lines = 3);

// How much larger view b shows the scene than view a, from their two-view matches: the
// median of e_b / e_a over the matched segments within 30 deg of horizontal whose midpoints
// lie at least 0.08 (normalized) above or below the horizon in both views, on the same side,
// with e = y / sqrt(1 + x^2) of the midpoint (the tangent of its elevation, which a rotation
// about the vertical axis leaves unchanged, and a lateral shift nearly so). Driving forward
// by d towards lines at horizontal distance D scales e by D / (D - d), so the result is > 1
// while b was taken ahead of a, 1 at b's place and < 1 past it. nullopt with fewer than
// min_lines such segments. `quantile` in [0, 1] picks another order statistic of the ratios
// than the median (0.5), the nearest rank: the Navigator's arrival takes an upper one (see
// navigator.cpp, kArrivalQuantile).
[[nodiscard]] std::optional<double> viewScale(const features::Features& a, const features::Features& b,
                                              std::span<const matching::Match> matches, std::size_t min_lines = 4,
                                              double quantile = 0.5);

}  // namespace linenav::map
