// SPDX-License-Identifier: MIT
// The world generator's layout: the plan's draw (legs, turns, branches, the end) and the
// union of the corridors' rectangles as walls and as floor rectangles (world_gen_layout.hpp).
#include "linenav/drivers/sim/world_gen_layout.hpp"

#include <algorithm>
#include <map>

namespace linenav::sim::gen {

namespace {

Mm drawWidth(Rng& rng) {
  // 1.5 to 3 m, most near 2 m: 1.5 + 1.5 u^1.6 has its median at 1.83 m and mean 2.08 m.
  return mm(1.5 + 1.5 * std::pow(rng.uniform(), 1.6), 50);
}

}  // namespace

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

}  // namespace linenav::sim::gen
