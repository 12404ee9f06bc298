// SPDX-License-Identifier: MIT
// The world generator's wall dressing: rows of identical lockers or doors, what stands at the
// turns and on the dead ends' walls, and the doors, posters, radiators and cabinets along the
// rest of the walls (world_gen_builder.hpp).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "linenav/drivers/sim/world_gen_builder.hpp"

namespace linenav::sim::gen {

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

}  // namespace linenav::sim::gen
