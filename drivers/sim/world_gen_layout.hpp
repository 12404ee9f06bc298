// SPDX-License-Identifier: MIT
// The world generator's layout (internal to world_gen*.cpp): its random draws, the integer
// millimetre geometry, the plan of corridor legs, turns and branches, and the walls from the
// boundary of the union of the corridors' rectangles.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "linenav/drivers/sim/world.hpp"

namespace linenav::sim::gen {

using Mm = std::int64_t;

// splitmix64: the same draws on every platform and standard library.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed * 0xD1B54A32D192ED03ull + 0x8CB92BA72F3D8DD7ull) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  int integer(int lo, int hi) { return lo + static_cast<int>(next() % static_cast<std::uint64_t>(hi - lo + 1)); }
  bool chance(double p) { return uniform() < p; }
  std::uint32_t seed32() { return static_cast<std::uint32_t>(next() >> 32); }
  // Index drawn with the given weights.
  std::size_t weighted(std::initializer_list<double> w) {
    double total = 0.0;
    for (double x : w) total += x;
    double r = uniform() * total;
    std::size_t i = 0;
    for (double x : w) {
      if (r < x) return i;
      r -= x;
      ++i;
    }
    return w.size() - 1;
  }

 private:
  std::uint64_t state_;
};

// Millimetres from metres, rounded to a step.
inline Mm mm(double metres, Mm step = 1) {
  return static_cast<Mm>(std::llround(metres * 1000.0 / step)) * step;
}
inline double metres(Mm v) {
  return static_cast<double>(v) / 1000.0;
}
// A metre value rounded to a step of 1/k m (so a world file writes it as a short decimal:
// dividing by the integer k gives the double nearest to it, multiplying by step would not).
inline double snapM(double v, double step = 0.001) {
  const double k = std::round(1.0 / step);
  return std::round(v * k) / k;
}

struct Pt {
  Mm x = 0;
  Mm y = 0;
};
inline Pt operator+(Pt a, Pt b) {
  return {a.x + b.x, a.y + b.y};
}
inline Pt operator-(Pt a, Pt b) {
  return {a.x - b.x, a.y - b.y};
}
// Scaled by k millimetres: for the unit directions below.
inline Pt along(Pt d, Mm k) {
  return {d.x * k, d.y * k};
}

inline constexpr Pt kDir[4] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};  // east, north, west, south
inline Pt leftOf(int dir) {
  return kDir[(dir + 1) % 4];
}
inline Eigen::Vector2d vec(Pt p) {
  return {metres(p.x), metres(p.y)};
}
inline Eigen::Vector2d unit(int dir) {
  return {static_cast<double>(kDir[dir].x), static_cast<double>(kDir[dir].y)};
}

struct Rect {
  Mm x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  [[nodiscard]] bool contains(double x, double y) const { return x > x0 && x < x1 && y > y0 && y < y1; }
};

inline Rect boundsOf(Pt a, Pt b) {
  return {std::min(a.x, b.x), std::min(a.y, b.y), std::max(a.x, b.x), std::max(a.y, b.y)};
}

// The rectangle from a + d * from to a + d * to, `left` to the left and `right` to the right.
inline Rect band(Pt a, int dir, Mm from, Mm to, Mm right, Mm left) {
  const Pt d = kDir[dir];
  const Pt n = leftOf(dir);
  return boundsOf(a + along(d, from) - along(n, right), a + along(d, to) + along(n, left));
}

inline bool overlap(const Rect& a, const Rect& b, Mm grow) {
  return a.x0 - grow < b.x1 + grow && b.x0 - grow < a.x1 + grow && a.y0 - grow < b.y1 + grow &&
         b.y0 - grow < a.y1 + grow;
}

enum class Density { Busy, Normal, Sparse, Bare };

struct Style {
  std::string texture = "plaster";
  std::uint32_t seed = 0;
  double rail = 0.0;
  double skirting = 0.1;
  Density density = Density::Normal;
  double width = 2.0;  // of the corridor the walls belong to, m
};

enum class TurnKind {
  Corner,  // an L
  Stem,    // the path comes up the stem of a T and turns into the bar; the other arm is a dead end
  Bar      // the path turns off a corridor that goes on ahead to a dead end
};

struct Turn {
  int sign = 1;  // +1 left
  TurnKind kind = TurnKind::Corner;
  Mm dead_end = 0;  // length of the dead-end arm beyond the junction square
};

struct Leg {
  Pt a, b;
  int dir = 0;
  Mm width = 2000;
  Mm back = 0;        // the corridor behind a
  Mm front = 0;       // the corridor beyond b
  bool link = false;  // the short leg between the two turns of a U
  [[nodiscard]] Mm length() const { return std::abs(b.x - a.x) + std::abs(b.y - a.y); }
};

struct Branch {
  int leg = 0;
  Mm at = 0;  // along the leg from a
  int side = 1;
  Mm width = 1800;
  Mm length = 4000;  // beyond the leg's side wall
};

struct Plan {
  std::vector<Leg> legs;
  std::vector<Turn> turns;
  std::vector<Branch> branches;
  std::vector<Rect> rects;  // legs, then branches
  bool dead_end = false;
  int end_repeat = 0;  // dead end's wall: 0 plain, 1 lockers, 2 identical doors
  Mm length = 0;
};

// A plan drawn from the generator's odds, or nothing when the draw does not fit its bounds.
std::optional<Plan> drawPlan(Rng& rng, bool short_world);

// A wall under construction: its description, what style it has and which stretches of it
// are already taken.
struct WallBuild {
  WallDesc desc;
  int rect = 0;  // the corridor it belongs to
  std::vector<std::pair<double, double>> taken;
  [[nodiscard]] double length() const { return (desc.to - desc.from).norm(); }
  [[nodiscard]] Eigen::Vector2d dir() const { return (desc.to - desc.from).normalized(); }
  [[nodiscard]] Eigen::Vector2d normal() const {
    const Eigen::Vector2d d = dir();
    return {-d.y(), d.x()};
  }
  [[nodiscard]] bool free(double a, double b, double margin) const {
    if (a < margin || b > length() - margin) return false;
    for (const auto& [x, y] : taken) {
      if (a < y + margin && b > x - margin) return false;
    }
    return true;
  }
};

// The boundary of the union of rectangles as walls, each with the free space on its left,
// merged into maximal straight runs.
std::vector<WallBuild> unionWalls(const std::vector<Rect>& rects);
// The union as non-overlapping rectangles (floors and ceilings must not overlap: coplanar
// patches would fight over the depth test).
std::vector<Rect> unionRects(const std::vector<Rect>& rects);

}  // namespace linenav::sim::gen
