// SPDX-License-Identifier: MIT
// World generator: a layout of corridor rectangles in integer millimetres, walls from the
// boundary of their union, then the things on and along the walls, lights, floors and
// ceilings, lighting zones, the path and the routes, and the checks a world must pass.
#include "linenav/drivers/sim/world_gen.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "linenav/core/yaml_reader.hpp"
#include "linenav/drivers/sim/teach.hpp"

namespace linenav::sim {

namespace {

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
Mm mm(double metres, Mm step = 1) {
  return static_cast<Mm>(std::llround(metres * 1000.0 / step)) * step;
}
double metres(Mm v) {
  return static_cast<double>(v) / 1000.0;
}
// A metre value rounded to a step of 1/k m (so a world file writes it as a short decimal:
// dividing by the integer k gives the double nearest to it, multiplying by step would not).
double snapM(double v, double step = 0.001) {
  const double k = std::round(1.0 / step);
  return std::round(v * k) / k;
}

struct Pt {
  Mm x = 0;
  Mm y = 0;
};
Pt operator+(Pt a, Pt b) {
  return {a.x + b.x, a.y + b.y};
}
Pt operator-(Pt a, Pt b) {
  return {a.x - b.x, a.y - b.y};
}
// Scaled by k millimetres: for the unit directions below.
Pt along(Pt d, Mm k) {
  return {d.x * k, d.y * k};
}

const Pt kDir[4] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};  // east, north, west, south
Pt leftOf(int dir) {
  return kDir[(dir + 1) % 4];
}
Eigen::Vector2d vec(Pt p) {
  return {metres(p.x), metres(p.y)};
}
Eigen::Vector2d unit(int dir) {
  return {static_cast<double>(kDir[dir].x), static_cast<double>(kDir[dir].y)};
}

struct Rect {
  Mm x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  [[nodiscard]] bool contains(double x, double y) const { return x > x0 && x < x1 && y > y0 && y < y1; }
};

Rect boundsOf(Pt a, Pt b) {
  return {std::min(a.x, b.x), std::min(a.y, b.y), std::max(a.x, b.x), std::max(a.y, b.y)};
}

// The rectangle from a + d * from to a + d * to, `left` to the left and `right` to the right.
Rect band(Pt a, int dir, Mm from, Mm to, Mm right, Mm left) {
  const Pt d = kDir[dir];
  const Pt n = leftOf(dir);
  return boundsOf(a + along(d, from) - along(n, right), a + along(d, to) + along(n, left));
}

bool overlap(const Rect& a, const Rect& b, Mm grow) {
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

Mm drawWidth(Rng& rng) {
  // 1.5 to 3 m, most near 2 m: 1.5 + 1.5 u^1.6 has its median at 1.83 m and mean 2.08 m.
  return mm(1.5 + 1.5 * std::pow(rng.uniform(), 1.6), 50);
}

std::optional<Plan> drawPlan(Rng& rng, bool short_world) {
  Plan p;
  const int nturns = short_world ? rng.integer(1, 2) : 1 + static_cast<int>(rng.weighted({0.2, 0.35, 0.3, 0.15}));
  std::vector<bool> link(static_cast<std::size_t>(nturns + 1), false);
  for (int k = 0; k < nturns;) {
    const int sign = rng.chance(0.5) ? 1 : -1;
    if (k + 1 < nturns && rng.chance(0.4)) {  // a U-turn: two turns the same way
      p.turns.push_back({sign});
      p.turns.push_back({sign});
      link[static_cast<std::size_t>(k + 1)] = true;
      k += 2;
    } else {
      p.turns.push_back({sign});
      k += 1;
    }
  }
  for (Turn& t : p.turns) {
    const std::size_t kind = rng.weighted({0.6, 0.2, 0.2});
    t.kind = kind == 0 ? TurnKind::Corner : kind == 1 ? TurnKind::Stem : TurnKind::Bar;
    t.dead_end = mm(short_world ? rng.uniform(1.5, 3.5) : rng.uniform(2.0, 6.0), 100);
  }
  const int nlegs = nturns + 1;
  std::vector<Mm> width(static_cast<std::size_t>(nlegs));
  width[0] = drawWidth(rng);
  for (int i = 1; i < nlegs; ++i)
    width[static_cast<std::size_t>(i)] = rng.chance(0.5) ? width[static_cast<std::size_t>(i - 1)] : drawWidth(rng);
  std::vector<Mm> length(static_cast<std::size_t>(nlegs));
  for (int i = 0; i < nlegs; ++i) {
    const auto u = static_cast<std::size_t>(i);
    if (link[u]) {
      // The legs before and after run side by side: keep 0.3 m of wall and 0.1 m between them.
      const Mm need = (width[u - 1] + width[u + 1]) / 2 + 400;
      length[u] = std::max(((need + 99) / 100) * 100, mm(rng.uniform(2.6, 5.0), 100));
    } else if (i == 0) {
      length[u] = mm(short_world ? rng.uniform(4.0, 8.0) : rng.uniform(5.0, 12.0), 100);
    } else {
      length[u] = mm(short_world ? rng.uniform(3.5, 6.5) : rng.uniform(4.0, 13.0), 100);
    }
  }
  p.dead_end = rng.chance(0.5);
  if (p.dead_end && rng.chance(0.35)) p.end_repeat = rng.chance(0.5) ? 1 : 2;
  // Two identical doors side by side need 2.3 m of end wall (0.9 m leaves, frames, a pier);
  // a narrower end gets the lockers.
  if (p.end_repeat == 2 && width.back() < 2300) p.end_repeat = 1;
  const Mm start_back = mm(rng.uniform(1.0, 1.6), 50);
  Mm end_front = p.dead_end ? mm(rng.uniform(0.8, 1.5), 50) : mm(rng.uniform(3.0, 6.0), 100);
  if (p.end_repeat == 1) end_front += 500;  // room for the lockers in front of the end wall

  Pt cur{0, 0};
  int dir = 0;
  for (int i = 0; i < nlegs; ++i) {
    const auto u = static_cast<std::size_t>(i);
    Leg leg;
    leg.a = cur;
    leg.dir = dir;
    leg.width = width[u];
    leg.link = link[u];
    leg.b = cur + along(kDir[dir], length[u]);
    cur = leg.b;
    if (i < nturns) dir = (dir + (p.turns[u].sign > 0 ? 1 : 3)) % 4;
    p.legs.push_back(leg);
    p.length += length[u];
  }
  for (int i = 0; i < nlegs; ++i) {
    const auto u = static_cast<std::size_t>(i);
    Leg& leg = p.legs[u];
    leg.back = i == 0 ? start_back
                      : p.legs[u - 1].width / 2 + (p.turns[u - 1].kind == TurnKind::Stem ? p.turns[u - 1].dead_end : 0);
    leg.front = i == nlegs - 1 ? end_front
                               : p.legs[u + 1].width / 2 + (p.turns[u].kind == TurnKind::Bar ? p.turns[u].dead_end : 0);
    p.rects.push_back(band(leg.a, leg.dir, -leg.back, leg.length() + leg.front, leg.width / 2, leg.width / 2));
  }
  // The other arm of a T where the path comes up the stem: behind the exit leg's start.
  // (Its rectangle is part of the exit leg's; nothing to add.)
  for (int i = 0; i < nlegs; ++i) {
    const Leg& leg = p.legs[static_cast<std::size_t>(i)];
    const Mm min_len = short_world ? 4500 : 7000;
    const double branch_odds = short_world ? 0.45 : 0.35;
    if (leg.link || leg.length() < min_len || !rng.chance(branch_odds)) continue;
    const Mm margin = short_world ? 2000 : 2500;
    Branch b;
    b.leg = i;
    b.at = mm(rng.uniform(metres(margin), metres(leg.length() - margin)), 100);
    b.side = rng.chance(0.5) ? 1 : -1;
    b.width = std::min<Mm>(drawWidth(rng), 2500);
    b.length = mm(short_world ? rng.uniform(2.0, 4.0) : rng.uniform(3.0, 8.0), 100);
    const Mm reach = leg.width / 2 + b.length;
    p.rects.push_back(band(leg.a + along(kDir[leg.dir], b.at), leg.dir, -b.width / 2, b.width / 2,
                           b.side > 0 ? 0 : reach, b.side > 0 ? reach : 0));
    p.branches.push_back(b);
  }
  // Corridors that are not joined keep >= 0.3 m of wall between them.
  const std::size_t nl = p.legs.size();
  auto joined = [&](std::size_t i, std::size_t j) {
    if (i > j) std::swap(i, j);
    if (j < nl) return j == i + 1;
    if (i < nl) return static_cast<std::size_t>(p.branches[j - nl].leg) == i;
    return false;
  };
  for (std::size_t i = 0; i < p.rects.size(); ++i) {
    for (std::size_t j = i + 1; j < p.rects.size(); ++j) {
      if (!joined(i, j) && overlap(p.rects[i], p.rects[j], 150)) return std::nullopt;
    }
  }
  const Mm lo = short_world ? 9000 : 18000;
  const Mm hi = short_world ? 16000 : 45000;
  if (p.length < lo || p.length > hi) return std::nullopt;
  return p;
}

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

// The rectangles' edges as a grid (coordinate compression: exact in millimetres) and which
// of its cells lie inside their union: the cell between xs[i], xs[i + 1] and ys[j], ys[j + 1]
// is inside when a rectangle contains its centre.
class UnionGrid {
 public:
  explicit UnionGrid(const std::vector<Rect>& rects) {
    for (const Rect& r : rects) {
      xs_.insert(xs_.end(), {r.x0, r.x1});
      ys_.insert(ys_.end(), {r.y0, r.y1});
    }
    for (std::vector<Mm>* v : {&xs_, &ys_}) {
      std::sort(v->begin(), v->end());
      v->erase(std::unique(v->begin(), v->end()), v->end());
    }
    nx_ = std::max(0, static_cast<int>(xs_.size()) - 1);
    ny_ = std::max(0, static_cast<int>(ys_.size()) - 1);
    cell_.assign(static_cast<std::size_t>(nx_ * ny_), 0);
    for (int i = 0; i < nx_; ++i) {
      for (int j = 0; j < ny_; ++j) {
        const double cx = 0.5 * static_cast<double>(x(i) + x(i + 1));
        const double cy = 0.5 * static_cast<double>(y(j) + y(j + 1));
        const bool in = std::any_of(rects.begin(), rects.end(), [&](const Rect& r) { return r.contains(cx, cy); });
        cell_[static_cast<std::size_t>(i * ny_ + j)] = in ? 1 : 0;
      }
    }
  }
  [[nodiscard]] int nx() const noexcept { return nx_; }  // cells along x
  [[nodiscard]] int ny() const noexcept { return ny_; }
  [[nodiscard]] Mm x(int i) const { return xs_[static_cast<std::size_t>(i)]; }
  [[nodiscard]] Mm y(int j) const { return ys_[static_cast<std::size_t>(j)]; }
  // False outside the grid.
  [[nodiscard]] bool inside(int i, int j) const noexcept {
    return i >= 0 && j >= 0 && i < nx_ && j < ny_ && cell_[static_cast<std::size_t>(i * ny_ + j)] != 0;
  }

 private:
  std::vector<Mm> xs_, ys_;
  int nx_ = 0, ny_ = 0;
  std::vector<char> cell_;
};

// The boundary of the union of rectangles as walls, each with the free space on its left,
// merged into maximal straight runs.
std::vector<WallBuild> unionWalls(const std::vector<Rect>& rects) {
  const UnionGrid grid(rects);
  const int nx = grid.nx();
  const int ny = grid.ny();
  auto inside = [&](int i, int j) { return grid.inside(i, j); };
  auto X = [&](int i) { return grid.x(i); };
  auto Y = [&](int j) { return grid.y(j); };
  std::vector<WallBuild> walls;
  auto add = [&](Pt from, Pt to) {
    WallBuild w;
    w.desc.from = vec(from);
    w.desc.to = vec(to);
    walls.push_back(w);
  };
  // Horizontal walls: free space above walks east, below walks west.
  for (int j = 0; j <= ny; ++j) {
    int run_start = -1;
    int run_kind = 0;
    for (int i = 0; i <= nx; ++i) {
      int kind = 0;
      if (i < nx) {
        const bool below = inside(i, j - 1);
        const bool above = inside(i, j);
        kind = below == above ? 0 : (above ? 1 : -1);
      }
      if (kind != run_kind) {
        if (run_kind == 1) add({X(run_start), Y(j)}, {X(i), Y(j)});
        if (run_kind == -1) add({X(i), Y(j)}, {X(run_start), Y(j)});
        run_start = i;
        run_kind = kind;
      }
    }
  }
  // Vertical walls: free space to the west walks north, to the east walks south.
  for (int i = 0; i <= nx; ++i) {
    int run_start = -1;
    int run_kind = 0;
    for (int j = 0; j <= ny; ++j) {
      int kind = 0;
      if (j < ny) {
        const bool west = inside(i - 1, j);
        const bool east = inside(i, j);
        kind = west == east ? 0 : (west ? 1 : -1);
      }
      if (kind != run_kind) {
        if (run_kind == 1) add({X(i), Y(run_start)}, {X(i), Y(j)});
        if (run_kind == -1) add({X(i), Y(j)}, {X(i), Y(run_start)});
        run_start = j;
        run_kind = kind;
      }
    }
  }
  return walls;
}

// The union as non-overlapping rectangles (floors and ceilings must not overlap: coplanar
// patches would fight over the depth test).
std::vector<Rect> unionRects(const std::vector<Rect>& rects) {
  const UnionGrid grid(rects);
  std::vector<Rect> out;
  std::map<std::pair<int, int>, std::size_t> open;  // x-run -> rect growing upwards
  for (int j = 0; j < grid.ny(); ++j) {
    std::map<std::pair<int, int>, std::size_t> next;
    int i = 0;
    while (i < grid.nx()) {
      if (!grid.inside(i, j)) {
        ++i;
        continue;
      }
      int k = i;
      while (k < grid.nx() && grid.inside(k, j)) ++k;
      const auto key = std::make_pair(i, k);
      if (const auto it = open.find(key); it != open.end()) {
        out[it->second].y1 = grid.y(j + 1);
        next[key] = it->second;
      } else {
        out.push_back({grid.x(i), grid.y(j), grid.x(k), grid.y(j + 1)});
        next[key] = out.size() - 1;
      }
      i = k;
    }
    open = std::move(next);
  }
  return out;
}

struct Poster {
  double w, h;
};
// ISO paper sizes, portrait and landscape, and a notice board.
constexpr Poster kPosters[] = {{0.21, 0.297}, {0.297, 0.42}, {0.42, 0.594}, {0.594, 0.841},
                               {0.297, 0.21}, {0.42, 0.297}, {0.594, 0.42}, {0.841, 0.594}};

class Builder {
 public:
  Builder(const Plan& plan, Rng& rng, const GenOptions& options) : plan_(plan), rng_(rng), options_(options) {}

  WorldDesc build();

 private:
  void drawStyles();
  void makeWalls();
  int findWall(const Eigen::Vector2d& point, const Eigen::Vector2d& normal, double* s) const;
  // A row of n identical things along the wall from world point `start` in direction `dir`
  // (a unit axis vector along the wall). Returns how many fitted.
  int lockerRow(const Eigen::Vector2d& start, const Eigen::Vector2d& dir, const Eigen::Vector2d& normal, int n,
                const std::string& id);
  int doorRow(const Eigen::Vector2d& start, const Eigen::Vector2d& dir, const Eigen::Vector2d& normal, int n,
              double pitch);
  void turnFeatures();
  void endWalls();
  void fillWalls();
  void addLights();
  void addLighting();
  void addFloors();
  void addPathAndRoutes();
  // Where the repeats start (the first 3.5 m of the first leg): nothing stands out from the
  // walls there, so an offset start is never placed in a cabinet.
  [[nodiscard]] bool inStartZone(const Eigen::Vector2d& p) const {
    const Leg& leg = plan_.legs.front();
    const Eigen::Vector2d r = p - vec(leg.a);
    return std::abs(r.dot(unit((leg.dir + 1) % 4))) <= metres(leg.width) / 2 + 0.01 && r.dot(unit(leg.dir)) <= 3.5;
  }
  [[nodiscard]] double clearWidthOf(int wall) const {
    return styles_[static_cast<std::size_t>(walls_[static_cast<std::size_t>(wall)].rect)].width;
  }

  const Plan& plan_;
  Rng& rng_;
  GenOptions options_;
  WorldDesc world_;
  std::vector<Style> styles_;  // one per rectangle
  std::vector<WallBuild> walls_;
  double wall_height_ = 2.6;
  std::uint32_t locker_seed_ = 0;
  int bare_leg_ = -1;
  bool lockers_at_turn_ = false;
  bool doors_at_turn_ = false;
  std::vector<std::string> features_;
};

void Builder::drawStyles() {
  wall_height_ = snapM(rng_.uniform(2.5, 3.1), 0.05);
  const double rail = rng_.chance(0.45) ? snapM(rng_.uniform(0.85, 1.0), 0.01) : 0.0;
  const double skirting = snapM(rng_.uniform(0.08, 0.15), 0.01);
  const std::size_t nl = plan_.legs.size();
  for (std::size_t i = 0; i < plan_.rects.size(); ++i) {
    Style s;
    static const char* kWalls[] = {"plaster", "paint", "blockwork", "wall_tiles"};
    s.texture = kWalls[rng_.weighted({0.35, 0.3, 0.2, 0.15})];
    s.seed = rng_.seed32() % 100000;
    s.rail = rng_.chance(0.8) ? rail : 0.0;
    s.skirting = skirting;
    const std::size_t d = rng_.weighted({0.25, 0.45, 0.3});
    s.density = d == 0 ? Density::Busy : d == 1 ? Density::Normal : Density::Sparse;
    s.width = i < nl ? metres(plan_.legs[i].width) : metres(plan_.branches[i - nl].width);
    if (i < nl && !plan_.legs[i].link && rng_.chance(0.15)) {  // low texture: smooth paint, no rail, little on it
      s.texture = "paint";
      s.rail = 0.0;
      s.density = Density::Sparse;
      if (std::find(features_.begin(), features_.end(), "low-texture") == features_.end())
        features_.push_back("low-texture");
    }
    styles_.push_back(s);
  }
  // A long bare stretch: one long leg with nothing on its walls.
  const Mm bare_min = options_.short_world ? 5500 : 9000;
  std::vector<int> candidates;
  for (std::size_t i = 0; i < nl; ++i) {
    if (!plan_.legs[i].link && plan_.legs[i].length() >= bare_min) candidates.push_back(static_cast<int>(i));
  }
  if (!candidates.empty() && rng_.chance(options_.short_world ? 0.4 : 0.35)) {
    bare_leg_ = candidates[static_cast<std::size_t>(rng_.integer(0, static_cast<int>(candidates.size()) - 1))];
    Style& s = styles_[static_cast<std::size_t>(bare_leg_)];
    s.density = Density::Bare;
    s.texture = rng_.chance(0.5) ? "plaster" : "paint";
    s.rail = 0.0;
    char buf[32];
    std::snprintf(buf, sizeof buf, "bare:%.1fm", metres(plan_.legs[static_cast<std::size_t>(bare_leg_)].length()));
    features_.push_back(buf);
  }
}

void Builder::makeWalls() {
  walls_ = unionWalls(plan_.rects);
  for (WallBuild& w : walls_) {
    const Eigen::Vector2d probe = 0.5 * (w.desc.from + w.desc.to) + 0.05 * w.normal();
    w.rect = -1;
    for (std::size_t r = 0; r < plan_.rects.size() && w.rect < 0; ++r) {
      if (plan_.rects[r].contains(probe.x() * 1000.0, probe.y() * 1000.0)) w.rect = static_cast<int>(r);
    }
    if (w.rect < 0) w.rect = 0;  // cannot happen: every wall borders some corridor
    const Style& s = styles_[static_cast<std::size_t>(w.rect)];
    w.desc.height = wall_height_;
    w.desc.texture = s.texture;
    w.desc.texture_seed = s.seed;
    w.desc.skirting = s.skirting;
    w.desc.rail = s.rail;
  }
}

int Builder::findWall(const Eigen::Vector2d& point, const Eigen::Vector2d& normal, double* s) const {
  for (std::size_t i = 0; i < walls_.size(); ++i) {
    const WallBuild& w = walls_[i];
    if (w.normal().dot(normal) < 0.99) continue;
    const Eigen::Vector2d d = w.dir();
    const Eigen::Vector2d r = point - w.desc.from;
    if (std::abs(d.x() * r.y() - d.y() * r.x()) > 0.002) continue;
    const double at = r.dot(d);
    if (at < 0.0 || at > w.length()) continue;
    *s = at;
    return static_cast<int>(i);
  }
  return -1;
}

int Builder::lockerRow(const Eigen::Vector2d& start, const Eigen::Vector2d& dir, const Eigen::Vector2d& normal, int n,
                       const std::string& id) {
  double s = 0.0;
  const int wi = findWall(start, normal, &s);
  if (wi < 0) return 0;
  const WallBuild& w = walls_[static_cast<std::size_t>(wi)];
  const double depth = snapM(rng_.uniform(0.45, 0.5), 0.01);
  if (clearWidthOf(wi) - depth < 1.2) return 0;  // a locker row leaves >= 1.2 m clear
  const double width = snapM(rng_.uniform(0.3, 0.45), 0.01);
  const double height = std::min(snapM(rng_.uniform(1.75, 1.95), 0.01), wall_height_ - 0.3);
  const double sign = dir.dot(w.dir()) > 0 ? 1.0 : -1.0;
  const std::uint32_t seed = ++locker_seed_ * 7919u + 17u;
  const double margin = 0.03;
  int placed = 0;
  std::vector<BoxDesc> row;
  double row_lo = std::numeric_limits<double>::infinity();
  double row_hi = -std::numeric_limits<double>::infinity();
  const double first = s + sign * margin;
  for (int k = 0; k < n; ++k) {
    const double a = first + sign * (k * width);
    const double b = a + sign * width;
    const double lo = std::min(a, b);
    const double hi = std::max(a, b);
    if (!w.free(lo, hi, 0.02)) break;  // (the row's own lockers are taken only after the loop)
    if (inStartZone(w.desc.from + w.dir() * (0.5 * (lo + hi)))) break;
    BoxDesc box;
    box.id = id + "_" + std::to_string(k);
    box.kind = "box";
    box.texture = "locker";
    box.seed = seed;
    const Eigen::Vector2d c = w.desc.from + w.dir() * (0.5 * (lo + hi)) + w.normal() * (depth / 2 + 0.005);
    box.center = {snapM(c.x()), snapM(c.y())};
    box.size = {width - 0.002, depth, height};
    // Local +y (the face built last but one) faces the corridor: yaw = the wall's direction.
    const double deg = std::round(std::atan2(w.dir().y(), w.dir().x()) * 180.0 / std::numbers::pi);
    box.yaw = deg * std::numbers::pi / 180.0;
    row.push_back(box);
    row_lo = std::min(row_lo, lo);
    row_hi = std::max(row_hi, hi);
    ++placed;
  }
  for (BoxDesc& box : row) world_.boxes.push_back(std::move(box));
  if (placed > 0) walls_[static_cast<std::size_t>(wi)].taken.emplace_back(row_lo, row_hi);
  return placed;
}

int Builder::doorRow(const Eigen::Vector2d& start, const Eigen::Vector2d& dir, const Eigen::Vector2d& normal, int n,
                     double pitch) {
  double s = 0.0;
  const int wi = findWall(start, normal, &s);
  if (wi < 0) return 0;
  WallBuild& w = walls_[static_cast<std::size_t>(wi)];
  const double sign = dir.dot(w.dir()) > 0 ? 1.0 : -1.0;
  const double width = 0.9;
  const double height = std::min(2.05, wall_height_ - 0.2);
  const std::uint32_t seed = rng_.seed32() % 100000 + 1;  // one seed: the doors are identical
  int placed = 0;
  for (int k = 0; k < n; ++k) {
    const double at = snapM(s + sign * (0.12 + width / 2 + k * pitch));
    if (!w.free(at - width / 2 - 0.07, at + width / 2 + 0.07, 0.05)) break;
    WallItem item;
    item.kind = WallItem::Kind::Door;
    item.at = at;
    item.width = width;
    item.height = height;
    item.seed = seed;
    w.desc.items.push_back(item);
    w.taken.emplace_back(at - width / 2 - 0.07, at + width / 2 + 0.07);
    ++placed;
  }
  return placed;
}

// Rows of identical lockers or doors where the path turns: on the wall the robot faces as it
// comes into the turn, or along the outer wall just before it.
void Builder::turnFeatures() {
  for (std::size_t k = 0; k < plan_.turns.size(); ++k) {
    const Turn& turn = plan_.turns[k];
    const Leg& in = plan_.legs[k];
    const Leg& out = plan_.legs[k + 1];
    const Eigen::Vector2d c = vec(in.b);
    const Eigen::Vector2d di = unit(in.dir);
    const Eigen::Vector2d dj = unit(out.dir);
    const double wi = metres(in.width);
    const double wj = metres(out.width);
    const std::size_t what = rng_.weighted({0.35, 0.3, 0.35});  // lockers, identical doors, nothing
    if (what == 2) continue;
    // The wall ahead of the approach: the exit's outer side, from the junction square on.
    const double from = turn.kind == TurnKind::Bar ? wi / 2 : -wi / 2;
    const Eigen::Vector2d ahead = c + di * (wj / 2) + dj * from;
    const bool outer_side = turn.kind != TurnKind::Stem && rng_.chance(0.4);
    if (what == 0) {
      int placed = 0;
      const std::string id = "lockers" + std::to_string(k + 1);
      const int n = rng_.integer(4, 9);
      if (outer_side) {
        // Along the approach's outer wall, ending at the corner of the junction square.
        placed = lockerRow(c + di * (wj / 2) - dj * (wi / 2) - di * 0.001, -di, dj, n, id);
      } else {
        placed = lockerRow(ahead + dj * 0.001, dj, -di, n, id);
      }
      if (placed >= 3) lockers_at_turn_ = true;
    } else {
      const int n = rng_.integer(3, 5);
      const double pitch = snapM(rng_.uniform(1.2, 2.2), 0.05);
      int placed = 0;
      if (outer_side) {
        placed = doorRow(c - di * (wj / 2 + 0.2) - dj * (wi / 2), -di, dj, n, pitch);
      } else {
        placed = doorRow(ahead + dj * 0.001, dj, -di, n, pitch);
      }
      if (placed >= 2) doors_at_turn_ = true;
    }
  }
  if (lockers_at_turn_) features_.push_back("lockers@turn");
  if (doors_at_turn_) features_.push_back("doors@turn");
}

// End walls: the start's back wall, the path's end, the dead ends of branches and arms.
void Builder::endWalls() {
  const Leg& last = plan_.legs.back();
  const Eigen::Vector2d d = unit(last.dir);
  const Eigen::Vector2d end_wall = vec(last.b) + d * metres(last.front);
  const double w = metres(last.width);
  if (plan_.dead_end) {
    features_.push_back("end:dead-end");
    double s = 0.0;
    const int wi = findWall(end_wall, -d, &s);
    if (wi >= 0 && plan_.end_repeat == 1) {
      const Eigen::Vector2d side = unit((last.dir + 1) % 4);
      const int n = static_cast<int>((w - 0.1) / 0.45);
      if (lockerRow(end_wall - side * (w / 2) + side * 0.001, side, -d, n, "end_lockers") >= 3) {
        features_.push_back("end:lockers");
      }
    } else if (wi >= 0 && plan_.end_repeat == 2) {
      const Eigen::Vector2d side = unit((last.dir + 1) % 4);
      if (doorRow(end_wall - side * (w / 2) + side * 0.001, side, -d, 2, snapM(w - 1.14)) == 2) {
        features_.push_back("end:doors");
      }
    }
  }
  // Radiators under the end walls, now and then.
  for (WallBuild& wall : walls_) {
    const double len = wall.length();
    const bool short_wall = len <= 3.05 && len >= 1.2;
    if (!short_wall || !rng_.chance(0.35)) continue;
    const double rw = std::min(snapM(rng_.uniform(0.6, 1.4), 0.05), len - 0.4);
    const double s0 = snapM(rng_.uniform(0.2, len - 0.2 - rw));
    if (!wall.free(s0, s0 + rw, 0.1)) continue;
    BoxDesc box;
    box.id = "radiator" + std::to_string(world_.boxes.size());
    box.texture = "radiator";
    const double depth = 0.09;
    const Eigen::Vector2d c = wall.desc.from + wall.dir() * (s0 + rw / 2) + wall.normal() * (depth / 2 + 0.03);
    box.center = {snapM(c.x()), snapM(c.y())};
    box.size = {rw, depth, snapM(rng_.uniform(0.5, 0.7), 0.05)};
    const double deg = std::round(std::atan2(wall.dir().y(), wall.dir().x()) * 180.0 / std::numbers::pi);
    box.yaw = deg * std::numbers::pi / 180.0;
    world_.boxes.push_back(box);
    wall.taken.emplace_back(s0, s0 + rw);
  }
}

// Doors, posters, notice boards, cabinets and radiators along the walls, as dense as the
// corridor's style says.
void Builder::fillWalls() {
  for (std::size_t wi = 0; wi < walls_.size(); ++wi) {
    WallBuild& w = walls_[wi];
    const Style& style = styles_[static_cast<std::size_t>(w.rect)];
    if (style.density == Density::Bare) continue;
    double lo = 0.4, hi = 1.5;
    if (style.density == Density::Normal) lo = 1.2, hi = 3.5;
    if (style.density == Density::Sparse) lo = 3.0, hi = 7.0;
    const double len = w.length();
    double s = rng_.uniform(0.1, lo + 0.2);
    while (s < len - 0.3) {
      const std::size_t kind = rng_.weighted({0.35, 0.45, 0.08, 0.06, 0.06});
      if (kind == 0) {  // door (now and then a double door)
        const bool dbl = rng_.chance(0.08);
        const double width = dbl ? snapM(rng_.uniform(1.6, 1.8), 0.05) : snapM(rng_.uniform(0.8, 1.0), 0.05);
        const double at = snapM(s + 0.07 + width / 2);
        if (w.free(at - width / 2 - 0.07, at + width / 2 + 0.07, 0.1)) {
          WallItem item;
          item.kind = WallItem::Kind::Door;
          item.at = at;
          item.width = width;
          item.height = std::min(snapM(rng_.uniform(2.0, 2.1), 0.05), wall_height_ - 0.2);
          item.open = rng_.chance(0.12);
          item.seed = rng_.seed32() % 100000 + 1;
          w.desc.items.push_back(item);
          w.taken.emplace_back(at - width / 2 - 0.07, at + width / 2 + 0.07);
          s = at + width / 2 + 0.07;
        }
      } else if (kind == 1 || kind == 2) {  // poster or notice board
        Poster size = kPosters[rng_.integer(0, 7)];
        double bottom = snapM(rng_.uniform(1.35, 1.65) - size.h / 2, 0.01);
        if (kind == 2) {
          size = {snapM(rng_.uniform(0.9, 1.5), 0.05), snapM(rng_.uniform(0.6, 1.0), 0.05)};
          bottom = snapM(rng_.uniform(0.9, 1.1), 0.01);
        }
        const double at = snapM(s + size.w / 2);
        if (bottom + size.h < wall_height_ - 0.05 && w.free(at - size.w / 2, at + size.w / 2, 0.08)) {
          WallItem item;
          item.kind = WallItem::Kind::Poster;
          item.at = at;
          item.width = size.w;
          item.height = size.h;
          item.bottom = bottom;
          item.seed = rng_.seed32() % 100000 + 1;
          w.desc.items.push_back(item);
          w.taken.emplace_back(at - size.w / 2, at + size.w / 2);
          s = at + size.w / 2;
        }
      } else {  // a cabinet or a radiator standing against the wall
        const bool cabinet = kind == 3;
        const double depth = cabinet ? snapM(rng_.uniform(0.4, 0.45), 0.01) : 0.09;
        const double bw = cabinet ? snapM(rng_.uniform(0.5, 1.0), 0.05) : snapM(rng_.uniform(0.6, 1.4), 0.05);
        const bool start = inStartZone(w.desc.from + w.dir() * (s + bw / 2));
        if (clearWidthOf(static_cast<int>(wi)) - depth >= 1.3 && w.free(s, s + bw, 0.1) && !(cabinet && start)) {
          BoxDesc box;
          box.id = (cabinet ? "cabinet" : "radiator") + std::to_string(world_.boxes.size());
          box.texture = cabinet ? "cabinet" : "radiator";
          box.seed = rng_.seed32() % 100000;
          const Eigen::Vector2d c =
              w.desc.from + w.dir() * (s + bw / 2) + w.normal() * (depth / 2 + (cabinet ? 0.01 : 0.03));
          box.center = {snapM(c.x()), snapM(c.y())};
          box.size = {bw, depth, cabinet ? snapM(rng_.uniform(0.9, 1.3), 0.05) : snapM(rng_.uniform(0.5, 0.7), 0.05)};
          const double deg = std::round(std::atan2(w.dir().y(), w.dir().x()) * 180.0 / std::numbers::pi);
          box.yaw = deg * std::numbers::pi / 180.0;
          world_.boxes.push_back(box);
          w.taken.emplace_back(s, s + bw);
          s += bw;
        }
      }
      s += rng_.uniform(lo, hi);
    }
  }
}

void Builder::addLights() {
  const std::size_t type = rng_.weighted({0.5, 0.3, 0.2});  // square, long across, long along
  const double spacing = snapM(rng_.uniform(2.4, 4.2), 0.1);
  const double la = type == 0 ? 0.6 : type == 1 ? 0.3 : 1.2;  // along the corridor
  const double lc = type == 0 ? 0.6 : type == 1 ? 1.2 : 0.3;  // across
  std::vector<Rect> placed;
  auto panel = [&](const Eigen::Vector2d& centre, int dir, double width) {
    const double across = std::min(lc, width - 0.5);
    const Eigen::Vector2d d = unit(dir).cwiseAbs();
    const Eigen::Vector2d half = 0.5 * (d * la + (Eigen::Vector2d(1, 1) - d) * across);
    const Rect r{mm(centre.x() - half.x()), mm(centre.y() - half.y()), mm(centre.x() + half.x()),
                 mm(centre.y() + half.y())};
    for (const Rect& q : placed) {
      if (overlap(q, r, 100)) return;
    }
    placed.push_back(r);
    RectDesc light;
    light.min = vec({r.x0, r.y0});
    light.max = vec({r.x1, r.y1});
    light.height = wall_height_ - 0.01;
    light.texture = "light";
    world_.lights.push_back(light);
  };
  auto row = [&](const Eigen::Vector2d& origin, int dir, double from, double to, double width) {
    double s = from + rng_.uniform(0.0, std::min(spacing, std::max(0.0, to - from)));
    for (; s <= to; s += spacing) panel(origin + unit(dir) * s, dir, width);
  };
  const std::size_t nl = plan_.legs.size();
  for (std::size_t i = 0; i < nl; ++i) {
    const Leg& leg = plan_.legs[i];
    const double len = metres(leg.length());
    const double from = i == 0 ? -metres(leg.back) + 0.6 : metres(plan_.legs[i - 1].width) / 2 + 0.4;
    const double to = i + 1 == nl ? len + metres(leg.front) - 0.6 : len - metres(plan_.legs[i + 1].width) / 2 - 0.4;
    row(vec(leg.a), leg.dir, from, to, metres(leg.width));
    if (i + 1 < nl && rng_.chance(0.7)) panel(vec(leg.b), leg.dir, metres(leg.width));
  }
  for (std::size_t k = 0; k < plan_.turns.size(); ++k) {
    const Turn& t = plan_.turns[k];
    const Leg& in = plan_.legs[k];
    const Leg& out = plan_.legs[k + 1];
    if (t.kind == TurnKind::Stem) {
      row(vec(in.b), (out.dir + 2) % 4, metres(in.width) / 2 + 0.4, metres(in.width) / 2 + metres(t.dead_end) - 0.5,
          metres(out.width));
    } else if (t.kind == TurnKind::Bar) {
      row(vec(in.b), in.dir, metres(out.width) / 2 + 0.4, metres(out.width) / 2 + metres(t.dead_end) - 0.5,
          metres(in.width));
    }
  }
  for (const Branch& b : plan_.branches) {
    const Leg& leg = plan_.legs[static_cast<std::size_t>(b.leg)];
    const int dir = b.side > 0 ? (leg.dir + 1) % 4 : (leg.dir + 3) % 4;
    const Eigen::Vector2d origin = vec(leg.a) + unit(leg.dir) * metres(b.at);
    row(origin, dir, metres(leg.width) / 2 + 0.4, metres(leg.width) / 2 + metres(b.length) - 0.5, metres(b.width));
  }
}

// Lighting zones: lights off or dimmer over part of a leg, or daylight from windows.
void Builder::addLighting() {
  const int zones = rng_.chance(options_.short_world ? 0.5 : 0.45) ? (rng_.chance(0.2) ? 2 : 1) : 0;
  bool dim = false, bright = false;
  for (int z = 0; z < zones; ++z) {
    int leg_index = 0;
    if (bare_leg_ >= 0 && rng_.chance(0.5)) {
      leg_index = bare_leg_;
    } else {
      leg_index = rng_.integer(0, static_cast<int>(plan_.legs.size()) - 1);
    }
    const Leg& leg = plan_.legs[static_cast<std::size_t>(leg_index)];
    const double len = metres(leg.length());
    const double zl = std::min(len, options_.short_world ? rng_.uniform(2.5, 5.0) : rng_.uniform(3.0, 8.0));
    const double z0 = rng_.uniform(0.0, len - zl);
    const double half = metres(leg.width) / 2 + 0.3;
    const Eigen::Vector2d d = unit(leg.dir);
    const Eigen::Vector2d n = unit((leg.dir + 1) % 4);
    const Eigen::Vector2d a = vec(leg.a) + d * z0 - n * half;
    const Eigen::Vector2d b = vec(leg.a) + d * (z0 + zl) + n * half;
    LightingZone zone;
    zone.min = {snapM(std::min(a.x(), b.x())), snapM(std::min(a.y(), b.y()))};
    zone.max = {snapM(std::max(a.x(), b.x())), snapM(std::max(a.y(), b.y()))};
    if (rng_.chance(0.7)) {
      zone.gain = snapM(rng_.uniform(0.4, 0.7), 0.01);
      dim = true;
    } else {
      zone.gain = snapM(rng_.uniform(1.25, 1.5), 0.01);
      bright = true;
    }
    zone.ramp = snapM(rng_.uniform(1.0, 2.5), 0.1);
    world_.lighting.push_back(zone);
  }
  if (dim) features_.push_back("dim");
  if (bright) features_.push_back("bright");
}

void Builder::addFloors() {
  const bool vinyl = rng_.chance(0.45);
  static const double kTiles[] = {0.3, 0.4, 0.5, 0.6};
  const double tile = kTiles[rng_.integer(0, 3)];
  const bool plain_ceiling = rng_.chance(0.3);
  for (const Rect& r : unionRects(plan_.rects)) {
    RectDesc f;
    f.min = vec({r.x0, r.y0});
    f.max = vec({r.x1, r.y1});
    f.texture = vinyl ? "vinyl" : "floor_tiles";
    f.tile = vinyl ? 0.0 : tile;
    world_.floors.push_back(f);
    RectDesc c = f;
    c.height = wall_height_;
    c.texture = plain_ceiling ? "paint" : "ceiling_tiles";
    c.tile = 0.0;
    world_.ceilings.push_back(c);
  }
  features_.push_back(vinyl ? "floor:vinyl" : "floor:tiles");
}

void Builder::addPathAndRoutes() {
  PathDesc& path = world_.path;
  path.speed = snapM(rng_.uniform(0.12, 0.2), 0.01);
  path.turn_speed = snapM(path.speed * rng_.uniform(0.45, 0.7), 0.005);
  path.turn_zone = snapM(rng_.uniform(0.8, 1.2), 0.1);
  path.waypoints.push_back(vec(plan_.legs.front().a));
  for (const Leg& leg : plan_.legs) path.waypoints.push_back(vec(leg.b));
  int arm = 0;
  for (std::size_t k = 0; k < plan_.turns.size(); ++k) {
    const Turn& t = plan_.turns[k];
    if (t.kind == TurnKind::Corner) continue;
    const Leg& in = plan_.legs[k];
    const Leg& out = plan_.legs[k + 1];
    const Eigen::Vector2d c = vec(in.b);
    const Eigen::Vector2d di = unit(in.dir);
    const Eigen::Vector2d dj = unit(out.dir);
    RouteDesc r;
    r.name = "arm" + std::to_string(++arm);
    const double back = std::min(2.0, metres(in.length()) - 0.3);
    r.waypoints = {c - di * back, c};
    if (t.kind == TurnKind::Stem) {
      r.waypoints.push_back(c - dj * (metres(in.width) / 2 + metres(t.dead_end) - 0.8));
    } else {
      r.waypoints.push_back(c + di * (metres(out.width) / 2 + metres(t.dead_end) - 0.8));
    }
    world_.routes.push_back(r);
  }
  int branch = 0;
  for (const Branch& b : plan_.branches) {
    const Leg& leg = plan_.legs[static_cast<std::size_t>(b.leg)];
    const Eigen::Vector2d d = unit(leg.dir);
    const Eigen::Vector2d n = unit((leg.dir + 1) % 4) * static_cast<double>(b.side);
    const Eigen::Vector2d x = vec(leg.a) + d * metres(b.at);
    RouteDesc r;
    r.name = "branch" + std::to_string(++branch);
    r.waypoints = {x - d * 2.0, x, x + n * (metres(leg.width) / 2 + metres(b.length) - 0.8)};
    world_.routes.push_back(r);
  }
}

WorldDesc Builder::build() {
  drawStyles();
  makeWalls();
  turnFeatures();
  endWalls();
  fillWalls();
  addLights();
  addLighting();
  addFloors();
  addPathAndRoutes();
  for (WallBuild& w : walls_) {
    std::sort(w.desc.items.begin(), w.desc.items.end(),
              [](const WallItem& a, const WallItem& b) { return a.at < b.at; });
    world_.walls.push_back(w.desc);
  }
  // What the world holds, in a fixed order.
  std::vector<std::string> head;
  head.push_back("turns:" + std::to_string(plan_.turns.size()));
  int u_turns = 0;
  for (const Leg& l : plan_.legs) u_turns += l.link ? 1 : 0;
  if (u_turns > 0) head.push_back(u_turns == 1 ? "u-turn" : "u-turn:" + std::to_string(u_turns));
  const bool t_turn =
      std::any_of(plan_.turns.begin(), plan_.turns.end(), [](const Turn& t) { return t.kind != TurnKind::Corner; });
  if (t_turn) head.push_back("t-turn");
  if (!plan_.branches.empty()) {
    head.push_back(plan_.branches.size() == 1 ? "t-pass" : "t-pass:" + std::to_string(plan_.branches.size()));
  }
  Mm wmin = std::numeric_limits<Mm>::max(), wmax = 0;
  for (const Leg& l : plan_.legs) {
    wmin = std::min(wmin, l.width);
    wmax = std::max(wmax, l.width);
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, "widths:%.2f-%.2f", metres(wmin), metres(wmax));
  features_.push_back(buf);
  std::snprintf(buf, sizeof buf, "length:%.1fm", metres(plan_.length));
  features_.push_back(buf);
  head.insert(head.end(), features_.begin(), features_.end());
  std::string joined;
  for (const std::string& f : head) joined += (joined.empty() ? "" : " ") + f;
  world_.features = joined;
  world_.name = genAddress(options_);
  std::snprintf(buf, sizeof buf, "generated building: %zu turn(s), %.1f m of path", plan_.turns.size(),
                metres(plan_.length));
  world_.description = buf;
  return world_;
}

// The scripted teach drives the path (pure pursuit with both look-aheads the project uses)
// clear of everything by the margins of the file comment.
bool teachFits(const Scene& scene, double lookahead) {
  TeachOptions o;
  o.lookahead = lookahead;
  o.rate_hz = 10.0;
  o.footprint = Footprint{};
  double disc = std::numeric_limits<double>::infinity();
  const TeachResult r = runTeach(scene, o, [&](const TeachFrame& f) {
    disc = std::min(disc, clearance(scene, Eigen::Vector2d(f.sample.pose.x, f.sample.pose.y)) - scene.robot_radius);
    return true;
  });
  return r.completed && !r.collision && r.min_clearance >= 0.10 && disc >= 0.03;
}

bool pathFits(const WorldDesc& world) {
  const Scene scene = buildScene(world);
  return teachFits(scene, 0.5) && teachFits(scene, 1.0);
}

}  // namespace

std::optional<GenOptions> parseGenAddress(const std::string& name) {
  if (name.rfind("gen:", 0) != 0) return std::nullopt;
  const std::string rest = name.substr(4);
  const auto colon = rest.find(':');
  const std::string seed = rest.substr(0, colon);
  const std::string size = colon == std::string::npos ? "" : rest.substr(colon + 1);
  GenOptions o;
  const bool digits = !seed.empty() && seed.size() <= 18 &&
                      std::all_of(seed.begin(), seed.end(), [](char c) { return c >= '0' && c <= '9'; });
  if (!digits || (colon != std::string::npos && size != "short")) {
    throw core::ConfigError("world '" + name + "': expected gen:SEED or gen:SEED:short (SEED a decimal integer)");
  }
  o.seed = std::stoull(seed);
  o.short_world = size == "short";
  return o;
}

std::string genAddress(const GenOptions& options) {
  return "gen:" + std::to_string(options.seed) + (options.short_world ? ":short" : "");
}

WorldDesc generateWorld(const GenOptions& options) {
  Rng rng(options.seed * 2 + (options.short_world ? 1 : 0));
  for (int attempt = 0; attempt < 2000; ++attempt) {
    const std::optional<Plan> plan = drawPlan(rng, options.short_world);
    if (!plan) continue;
    Builder builder(*plan, rng, options);
    WorldDesc world = builder.build();
    if (!pathFits(world)) continue;
    // Routes the teach cannot drive (an arm too tight for the turn) are left out.
    std::vector<RouteDesc> routes;
    for (const RouteDesc& r : world.routes) {
      if (pathFits(withRoute(world, r.name))) routes.push_back(r);
    }
    world.routes = std::move(routes);
    return world;
  }
  throw std::runtime_error("world generator: no draw for " + genAddress(options) + " passed its checks");
}

std::vector<std::string> featureTokens(const WorldDesc& world) {
  std::vector<std::string> out;
  std::istringstream in(world.features);
  std::string token;
  while (in >> token) out.push_back(token);
  return out;
}

bool hasFeature(const WorldDesc& world, const std::string& name) {
  for (const std::string& t : featureTokens(world)) {
    if (t == name || t.rfind(name + ":", 0) == 0) return true;
  }
  return false;
}

}  // namespace linenav::sim
