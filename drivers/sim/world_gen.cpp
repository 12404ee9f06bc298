// SPDX-License-Identifier: MIT
// World generator: a layout of corridor rectangles in integer millimetres, walls from the
// boundary of their union, then the things on and along the walls, lights, floors and
// ceilings, lighting zones, the path and the routes, and the checks a world must pass.
//
// The layout is world_gen_layout.cpp, the wall dressing world_gen_dressing.cpp; this file
// draws the walls' styles, adds lights, floors, lighting zones, the path and the routes,
// and checks each draw before it is returned.
#include "linenav/drivers/sim/world_gen.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "linenav/core/yaml_reader.hpp"
#include "linenav/drivers/sim/teach.hpp"
#include "linenav/drivers/sim/world_gen_builder.hpp"

namespace linenav::sim {

namespace gen {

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

}  // namespace gen

namespace {

using gen::Builder;
using gen::Plan;
using gen::Rng;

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
