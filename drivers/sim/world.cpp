// SPDX-License-Identifier: MIT
// World files: parsing and validation, scene construction, centre-line path, collisions.
#include "linenav/drivers/sim/world.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <numbers>
#include <set>
#include <sstream>
#include <stdexcept>

#include "linenav/core/yaml_reader.hpp"
#include "linenav/drivers/sim/world_gen.hpp"

namespace linenav::sim {

namespace {

namespace fs = std::filesystem;
using core::YamlReader;

const std::vector<std::string> kTextureNames = {"plaster", "floor_tiles", "ceiling_tiles", "wood",   "door_frame",
                                                "opening", "skirting",    "poster",        "light",  "cardboard",
                                                "cabinet", "concrete",    "tabletop",      "person", "radiator",
                                                "paint",   "blockwork",   "wall_tiles",    "locker", "vinyl"};

Eigen::Vector2d readPoint(YamlReader& parent, const std::string& key) {
  if (!parent.has(key)) parent.fail(key, "missing required key (expected {x: .., y: ..})");
  YamlReader r = parent.section(key);
  Eigen::Vector2d p;
  r.require("x", p.x());
  r.require("y", p.y());
  r.finish();
  return p;
}

void readTexture(YamlReader& r, std::string& out) {
  r.get("texture", out, core::oneOf(kTextureNames));
}

WallItem readItem(YamlReader& r, double wall_length, double wall_height) {
  WallItem item;
  std::string kind;
  r.require("kind", kind, core::oneOf({"door", "poster"}));
  item.kind = kind == "door" ? WallItem::Kind::Door : WallItem::Kind::Poster;
  if (item.kind == WallItem::Kind::Door) {
    item.width = 0.9;
    item.height = 2.05;
    item.bottom = 0.0;
  }
  r.require("at", item.at, core::inRange(0.0, wall_length));
  r.get("width", item.width, core::inRange(0.05, wall_length));
  r.get("height", item.height, core::inRange(0.05, wall_height));
  if (item.kind == WallItem::Kind::Poster) {
    r.get("bottom", item.bottom, core::inRange(0.0, wall_height));
    if (item.bottom + item.height > wall_height) r.fail("height", "poster reaches above the wall");
  } else {
    r.get("open", item.open);
  }
  r.get("seed", item.seed);
  if (item.at - item.width / 2 < 0.0 || item.at + item.width / 2 > wall_length) {
    r.fail("at", "item does not fit on the wall (wall length " + std::to_string(wall_length) + " m)");
  }
  r.finish();
  return item;
}

RectDesc readRect(YamlReader& r, double default_height, const std::string& default_texture, bool need_height) {
  RectDesc rect;
  rect.min = readPoint(r, "min");
  rect.max = readPoint(r, "max");
  if (rect.max.x() <= rect.min.x() || rect.max.y() <= rect.min.y()) r.fail("max", "must be > min in x and y");
  rect.height = default_height;
  if (need_height) r.get("height", rect.height, core::inRange(0.1, 20.0));
  rect.texture = default_texture;
  readTexture(r, rect.texture);
  r.get("tile", rect.tile, core::inRange(0.0, 5.0));
  r.finish();
  return rect;
}

std::vector<Eigen::Vector2d> readWaypoints(YamlReader& parent) {
  std::vector<Eigen::Vector2d> out;
  for (YamlReader& r : parent.sequence("waypoints")) {
    Eigen::Vector2d p;
    r.require("x", p.x());
    r.require("y", p.y());
    r.finish();
    if (!out.empty() && (p - out.back()).norm() < 0.05) r.fail("x", "waypoint closer than 5 cm to the previous one");
    out.push_back(p);
  }
  if (out.size() < 2) parent.fail("waypoints", "need at least 2 waypoints");
  return out;
}

WorldDesc parseWorld(YamlReader root) {
  WorldDesc w;
  w.file = root.file();
  root.require("name", w.name, core::nonEmpty());
  root.get("description", w.description);
  double wall_height = 2.6;
  root.get("wall_height", wall_height, core::inRange(0.5, 20.0));
  root.get("robot_radius", w.robot_radius, core::inRange(0.05, 2.0));
  double default_rail = 0.0;
  root.get("rail_height", default_rail, core::inRange(0.0, wall_height - 0.05));

  for (YamlReader& wr : root.sequence("walls")) {
    WallDesc wall;
    wall.from = readPoint(wr, "from");
    wall.to = readPoint(wr, "to");
    const double length = (wall.to - wall.from).norm();
    if (length < 0.01) wr.fail("to", "wall has zero length");
    wall.height = wall_height;
    wr.get("height", wall.height, core::inRange(0.1, 20.0));
    readTexture(wr, wall.texture);
    wr.getOptional("texture_seed", wall.texture_seed);
    wr.get("skirting", wall.skirting, core::inRange(0.0, 0.5));
    wall.rail = default_rail;
    wr.get("rail", wall.rail, core::inRange(0.0, wall.height - 0.05));
    for (YamlReader& ir : wr.sequence("items", false)) wall.items.push_back(readItem(ir, length, wall.height));
    wr.finish();
    w.walls.push_back(std::move(wall));
  }
  for (YamlReader& r : root.sequence("floors")) w.floors.push_back(readRect(r, 0.0, "floor_tiles", false));
  for (YamlReader& r : root.sequence("ceilings", false)) w.ceilings.push_back(readRect(r, wall_height, "ceiling_tiles", true));
  for (YamlReader& r : root.sequence("lights", false)) w.lights.push_back(readRect(r, wall_height - 0.01, "light", true));
  for (YamlReader& r : root.sequence("boxes", false)) {
    BoxDesc b;
    r.require("id", b.id, core::nonEmpty());
    r.get("kind", b.kind, core::oneOf({"box", "table", "pillar", "person"}));
    b.center = readPoint(r, "center");
    if (!r.has("size")) r.fail("size", "missing required key (expected {x: .., y: .., z: ..})");
    YamlReader sr = r.section("size");
    sr.require("x", b.size.x(), core::inRange(0.01, 50.0));
    sr.require("y", b.size.y(), core::inRange(0.01, 50.0));
    sr.require("z", b.size.z(), core::inRange(0.01, 20.0));
    sr.finish();
    double yaw_deg = 0.0;
    r.get("yaw_deg", yaw_deg, core::inRange(-360.0, 360.0));
    b.yaw = yaw_deg * std::numbers::pi / 180.0;
    if (b.kind == "pillar") b.texture = "concrete";
    if (b.kind == "table") b.texture = "tabletop";
    if (b.kind == "person") b.texture = "person";
    readTexture(r, b.texture);
    r.get("seed", b.seed);
    r.finish();
    for (const BoxDesc& other : w.boxes) {
      if (other.id == b.id) r.fail("id", "duplicate box id '" + b.id + "'");
    }
    w.boxes.push_back(std::move(b));
  }
  for (YamlReader& r : root.sequence("lighting", false)) {
    LightingZone z;
    z.min = readPoint(r, "min");
    z.max = readPoint(r, "max");
    if (z.max.x() <= z.min.x() || z.max.y() <= z.min.y()) r.fail("max", "must be > min in x and y");
    r.require("gain", z.gain, core::inRange(0.05, 5.0));
    r.get("ramp", z.ramp, core::inRange(0.0, 20.0));
    r.finish();
    w.lighting.push_back(z);
  }
  YamlReader pr = root.section("path");
  if (!root.has("path")) root.fail("path", "missing required key (the centre line for the teach run)");
  w.path.waypoints = readWaypoints(pr);
  pr.get("speed", w.path.speed, core::inRange(0.01, 1.2));
  pr.get("turn_speed", w.path.turn_speed, core::inRange(0.01, 1.2));
  pr.get("turn_zone", w.path.turn_zone, core::inRange(0.0, 10.0));
  pr.finish();
  for (YamlReader& r : root.sequence("routes", false)) {
    RouteDesc route;
    r.require("name", route.name, core::nonEmpty());
    for (const RouteDesc& other : w.routes) {
      if (other.name == route.name) r.fail("name", "duplicate route name '" + route.name + "'");
    }
    route.waypoints = readWaypoints(r);
    r.finish();
    w.routes.push_back(std::move(route));
  }
  root.get("features", w.features);
  root.finish();
  return w;
}

// A vertical rectangle over the 2D edge a -> b, visible from the left of a -> b.
Patch verticalPatch(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double z0, double z1, int texture) {
  const Eigen::Vector2d d = (b - a).normalized();
  Patch p;
  p.origin = Eigen::Vector3d(b.x(), b.y(), z1);
  p.u = Eigen::Vector3d(-d.x(), -d.y(), 0.0);
  p.v = Eigen::Vector3d(0, 0, -1);
  p.width = (b - a).norm();
  p.height = z1 - z0;
  p.texture = texture;
  // Walls facing different ways get different brightness, as under a real ceiling light.
  const Eigen::Vector2d n(-d.y(), d.x());
  p.shade = static_cast<float>(0.82 + 0.1 * n.x() + 0.06 * n.y());
  return p;
}

Patch horizontalPatch(const RectDesc& r, bool facing_up, int texture) {
  Patch p;
  p.width = r.max.x() - r.min.x();
  p.height = r.max.y() - r.min.y();
  p.u = Eigen::Vector3d(1, 0, 0);
  if (facing_up) {  // seen from above: down in the image is -y
    p.origin = Eigen::Vector3d(r.min.x(), r.max.y(), r.height);
    p.v = Eigen::Vector3d(0, -1, 0);
    p.tex_s = r.min.x();
    p.tex_t = -r.max.y();
  } else {  // seen from below
    p.origin = Eigen::Vector3d(r.min.x(), r.min.y(), r.height);
    p.v = Eigen::Vector3d(0, 1, 0);
    p.tex_s = r.min.x();
    p.tex_t = r.min.y();
  }
  p.texture = texture;
  return p;
}

// Colour of a surface kind (B, G, R factors on the gray texture); posters and people get a
// hue from their seed.
std::array<float, 3> tintFor(TextureKind kind, std::uint32_t seed) {
  switch (kind) {
    case TextureKind::Plaster: return {0.93f, 1.0f, 1.04f};
    case TextureKind::FloorTiles: return {1.04f, 1.0f, 0.95f};
    case TextureKind::CeilingTiles: return {1.0f, 1.0f, 1.0f};
    case TextureKind::Wood: return {0.62f, 0.88f, 1.22f};
    case TextureKind::DoorFrame: return {1.05f, 1.0f, 0.95f};
    case TextureKind::Skirting: return {0.9f, 0.95f, 1.08f};
    case TextureKind::Cardboard: return {0.62f, 0.9f, 1.2f};
    case TextureKind::Cabinet: return {1.1f, 1.0f, 0.92f};
    case TextureKind::Tabletop: return {0.75f, 0.95f, 1.15f};
    case TextureKind::Radiator: return {1.0f, 1.0f, 1.02f};
    case TextureKind::Poster:
    case TextureKind::Person: {
      const float h = static_cast<float>((seed * 2654435761u) % 360u) * 3.14159265f / 180.0f;
      return {1.0f + 0.25f * std::cos(h), 1.0f + 0.25f * std::cos(h - 2.094f), 1.0f + 0.25f * std::cos(h + 2.094f)};
    }
    default: return {1.0f, 1.0f, 1.0f};
  }
}

void addSegment(Scene& scene, const Eigen::Vector2d& a, const Eigen::Vector2d& b, std::string what) {
  scene.obstacles.push_back(Segment2{a, b, std::move(what)});
}

void addBox(Scene& scene, const BoxDesc& box) {
  const double c = std::cos(box.yaw);
  const double s = std::sin(box.yaw);
  auto corner = [&](double dx, double dy) {
    return Eigen::Vector2d(box.center.x() + c * dx - s * dy, box.center.y() + s * dx + c * dy);
  };
  const double hx = box.size.x() / 2;
  const double hy = box.size.y() / 2;
  const std::string tag = "box:" + box.id;
  auto solid = [&](double cx, double cy, double sx, double sy, double z0, double z1, const TextureSpec& spec,
                   bool top) {
    // Corners counter-clockwise; outside is on the right of each edge, so faces are built
    // from b to a to be visible from the left.
    const Eigen::Vector2d q[4] = {corner(cx - sx, cy - sy), corner(cx + sx, cy - sy), corner(cx + sx, cy + sy),
                                  corner(cx - sx, cy + sy)};
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector2d& a = q[i];
      const Eigen::Vector2d& b = q[(i + 1) % 4];
      TextureSpec face = spec;
      face.seed = spec.seed * 7 + static_cast<std::uint32_t>(i);
      face.width = (b - a).norm();
      face.height = z1 - z0;
      Patch p = verticalPatch(b, a, z0, z1, scene.addTexture(face));
      p.tag = tag;
      scene.patches.push_back(p);
    }
    if (top) {
      Patch p;
      p.origin = Eigen::Vector3d(q[3].x(), q[3].y(), z1);
      const Eigen::Vector2d ux = (q[2] - q[3]).normalized();
      const Eigen::Vector2d vy = (q[0] - q[3]).normalized();
      p.u = Eigen::Vector3d(ux.x(), ux.y(), 0);
      p.v = Eigen::Vector3d(vy.x(), vy.y(), 0);
      p.width = (q[2] - q[3]).norm();
      p.height = (q[0] - q[3]).norm();
      TextureSpec face = spec;
      face.width = p.width;
      face.height = p.height;
      face.seed = spec.seed * 7 + 5;
      p.texture = scene.addTexture(face);
      p.shade = 1.05f;
      p.tag = tag;
      scene.patches.push_back(p);
      if (z0 > 0.0) {  // a table top is seen from below by a low camera
        Patch under = p;
        under.origin.z() = z0;
        under.shade = 0.55f;
        scene.patches.push_back(under);
      }
    }
  };
  TextureSpec spec{textureFromName(box.texture), box.seed, 0.0, 0.0, 0.0};
  if (box.kind == "table") {
    const double top = 0.04;
    solid(0, 0, hx, hy, box.size.z() - top, box.size.z(), spec, true);
    const double leg = 0.025;
    TextureSpec legs{TextureKind::Cabinet, box.seed + 11, 0.0, 0.0, 0.0};
    for (double lx : {-hx + 0.06, hx - 0.06}) {
      for (double ly : {-hy + 0.06, hy - 0.06}) solid(lx, ly, leg, leg, 0.0, box.size.z() - top, legs, false);
    }
  } else {
    solid(0, 0, hx, hy, 0.0, box.size.z(), spec, true);
  }
  const Eigen::Vector2d q[4] = {corner(-hx, -hy), corner(hx, -hy), corner(hx, hy), corner(-hx, hy)};
  for (int i = 0; i < 4; ++i) addSegment(scene, q[i], q[(i + 1) % 4], box.kind + " " + box.id);
}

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

// Brightness factor of the lighting zones at a point (1 outside every zone's reach).
double lightingAt(const std::vector<LightingZone>& zones, const Eigen::Vector2d& p) {
  double f = 1.0;
  for (const LightingZone& z : zones) {
    auto weight = [&](double v, double lo, double hi) {
      const double out = std::max({lo - v, v - hi, 0.0});
      if (z.ramp <= 0.0) return out > 0.0 ? 0.0 : 1.0;
      return std::clamp(1.0 - out / z.ramp, 0.0, 1.0);
    };
    f *= 1.0 + (z.gain - 1.0) * weight(p.x(), z.min.x(), z.max.x()) * weight(p.y(), z.min.y(), z.max.y());
  }
  return f;
}

// Where the lighting field may bend along one horizontal axis (0 = x, 1 = y).
std::vector<double> lightingBreaks(const std::vector<LightingZone>& zones, int axis) {
  std::vector<double> out;
  for (const LightingZone& z : zones) {
    const double lo = axis == 0 ? z.min.x() : z.min.y();
    const double hi = axis == 0 ? z.max.x() : z.max.y();
    for (double v : {lo - z.ramp, lo, hi, hi + z.ramp}) out.push_back(v);
  }
  return out;
}

// Lighting zones applied to the patches. Repeating surfaces (walls, floors, ceilings,
// skirting, rails) are cut where the field bends along an axis-aligned direction and get a
// brightness that changes linearly across each piece, so a zone fades in without a visible
// step (a step would be a false edge); the cut pieces continue the texture exactly. Items
// (doors, posters, furniture, light panels) take the factor at their centre.
void applyLighting(Scene& scene, const std::vector<LightingZone>& zones) {
  const std::vector<double> breaks[2] = {lightingBreaks(zones, 0), lightingBreaks(zones, 1)};
  auto reaches = [&](const Patch& p) {
    Eigen::Vector2d lo(1e18, 1e18), hi(-1e18, -1e18);
    for (const Eigen::Vector3d& c : {p.origin, p.point(p.width, 0), p.point(0, p.height), p.point(p.width, p.height)}) {
      lo = lo.cwiseMin(c.head<2>());
      hi = hi.cwiseMax(c.head<2>());
    }
    for (const LightingZone& z : zones) {
      if (lo.x() <= z.max.x() + z.ramp && hi.x() >= z.min.x() - z.ramp && lo.y() <= z.max.y() + z.ramp &&
          hi.y() >= z.min.y() - z.ramp) {
        return true;
      }
    }
    return false;
  };
  // Cut positions along a direction of the patch (u when along_u) where it crosses a break.
  auto cuts = [&](const Patch& p, bool along_u) {
    const Eigen::Vector3d dir = along_u ? p.u : p.v;
    const double len = along_u ? p.width : p.height;
    std::vector<double> out;
    for (int axis = 0; axis < 2; ++axis) {
      const double step = dir[axis];
      if (std::abs(step) < 1e-9) continue;
      for (double b : breaks[axis]) {
        const double s = (b - p.origin[axis]) / step;
        if (s > 1e-3 && s < len - 1e-3) out.push_back(s);
      }
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end(), [](double a, double b) { return b - a < 1e-3; }), out.end());
    return out;
  };
  const std::size_t n = scene.patches.size();
  std::vector<Patch> extra;
  for (std::size_t i = 0; i < n; ++i) {
    Patch& p = scene.patches[i];
    if (!reaches(p)) continue;
    const TextureSpec& tex = scene.textures[static_cast<std::size_t>(p.texture)];
    const bool repeating = tex.width == 0.0 && tex.height == 0.0;
    if (!repeating) {
      const Eigen::Vector3d c = p.point(p.width / 2, p.height / 2);
      p.shade = static_cast<float>(p.shade * lightingAt(zones, c.head<2>()));
      continue;
    }
    std::vector<double> su = cuts(p, true);
    std::vector<double> sv = cuts(p, false);
    su.insert(su.begin(), 0.0);
    su.push_back(p.width);
    sv.insert(sv.begin(), 0.0);
    sv.push_back(p.height);
    const Patch whole = p;
    bool first = true;
    for (std::size_t a = 0; a + 1 < su.size(); ++a) {
      for (std::size_t b = 0; b + 1 < sv.size(); ++b) {
        Patch q = whole;
        q.origin = whole.point(su[a], sv[b]);
        q.width = su[a + 1] - su[a];
        q.height = sv[b + 1] - sv[b];
        q.tex_s = whole.tex_s + su[a];
        q.tex_t = whole.tex_t + sv[b];
        const double f00 = lightingAt(zones, q.origin.head<2>());
        const double f10 = lightingAt(zones, q.point(q.width, 0).head<2>());
        const double f01 = lightingAt(zones, q.point(0, q.height).head<2>());
        q.shade = static_cast<float>(whole.shade * f00);
        q.shade_du = static_cast<float>(whole.shade * (f10 - f00) / q.width);
        q.shade_dv = static_cast<float>(whole.shade * (f01 - f00) / q.height);
        if (first) {
          p = q;  // the first piece keeps the index (light panels are referred to by index)
          first = false;
        } else {
          extra.push_back(q);
        }
      }
    }
  }
  for (Patch& q : extra) scene.patches.push_back(std::move(q));
}

}  // namespace

const std::vector<std::string>& textureNames() { return kTextureNames; }

TextureKind textureFromName(const std::string& name) {
  for (std::size_t i = 0; i < kTextureNames.size(); ++i) {
    if (kTextureNames[i] == name) return static_cast<TextureKind>(i);
  }
  throw std::invalid_argument("unknown texture '" + name + "'");
}

std::string textureName(TextureKind kind) { return kTextureNames.at(static_cast<std::size_t>(kind)); }

WorldDesc loadWorld(const std::string& path) {
  if (const std::optional<GenOptions> gen = parseGenAddress(path)) return generateWorld(*gen);
  return parseWorld(YamlReader::fromFile(path));
}

WorldDesc loadWorldFromString(const std::string& text, const std::string& name) {
  return parseWorld(YamlReader::fromString(text, name));
}

std::string findWorld(const std::string& name_or_path) {
  if (parseGenAddress(name_or_path)) return name_or_path;  // throws for a malformed gen: address
  if (fs::is_regular_file(name_or_path)) return name_or_path;
  std::vector<fs::path> dirs;
  if (const char* env = std::getenv("LINENAV_WORLDS")) dirs.emplace_back(env);
  dirs.emplace_back("conf/worlds");
#ifdef LINENAV_SOURCE_DIR
  dirs.emplace_back(fs::path(LINENAV_SOURCE_DIR) / "conf/worlds");
#endif
#ifdef LINENAV_INSTALL_DATADIR
  dirs.emplace_back(fs::path(LINENAV_INSTALL_DATADIR) / "linenav/conf/worlds");
#endif
  std::string looked;
  for (const fs::path& dir : dirs) {
    const fs::path candidate = dir / (name_or_path + ".yaml");
    if (fs::is_regular_file(candidate)) return candidate.string();
    looked += (looked.empty() ? "" : ", ") + candidate.string();
  }
  throw core::ConfigError("world '" + name_or_path + "': no such file (looked for " + looked + ")");
}

WorldDesc withRoute(WorldDesc world, const std::string& route) {
  for (const RouteDesc& r : world.routes) {
    if (r.name == route) {
      world.path.waypoints = r.waypoints;
      return world;
    }
  }
  std::string known;
  for (const RouteDesc& r : world.routes) known += (known.empty() ? "" : ", ") + r.name;
  throw core::ConfigError("world '" + world.name + "': no route '" + route +
                          "' (routes: " + (known.empty() ? "none" : known) + ")");
}

namespace {

// Shortest decimal that reads back as the same double.
std::string num(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string point(const Eigen::Vector2d& p) {
  return "{x: " + num(p.x()) + ", y: " + num(p.y()) + "}";
}

// A YAML double-quoted scalar.
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

void writeWaypoints(std::ostringstream& out, const std::vector<Eigen::Vector2d>& points, const std::string& indent) {
  out << indent << "waypoints:\n";
  for (const Eigen::Vector2d& p : points) out << indent << "  - " << point(p) << "\n";
}

void writeRect(std::ostringstream& out, const RectDesc& r, bool height) {
  out << "  - {min: " << point(r.min) << ", max: " << point(r.max);
  if (height) out << ", height: " << num(r.height);
  out << ", texture: " << r.texture << ", tile: " << num(r.tile) << "}\n";
}

}  // namespace

std::string worldToYaml(const WorldDesc& w) {
  std::ostringstream out;
  out << "name: " << quoted(w.name) << "\n";
  out << "description: " << quoted(w.description) << "\n";
  if (!w.features.empty()) out << "features: " << quoted(w.features) << "\n";
  double wall_height = 0.5;  // the largest wall, so every height below is in range
  for (const WallDesc& wall : w.walls) wall_height = std::max(wall_height, wall.height);
  out << "wall_height: " << num(wall_height) << "\n";
  out << "robot_radius: " << num(w.robot_radius) << "\n";
  out << "walls:\n";
  for (const WallDesc& wall : w.walls) {
    out << "  - from: " << point(wall.from) << "\n";
    out << "    to: " << point(wall.to) << "\n";
    out << "    height: " << num(wall.height) << "\n";
    out << "    texture: " << wall.texture << "\n";
    if (wall.texture_seed) out << "    texture_seed: " << *wall.texture_seed << "\n";
    out << "    skirting: " << num(wall.skirting) << "\n";
    out << "    rail: " << num(wall.rail) << "\n";
    if (wall.items.empty()) continue;
    out << "    items:\n";
    for (const WallItem& item : wall.items) {
      const bool door = item.kind == WallItem::Kind::Door;
      out << "      - {kind: " << (door ? "door" : "poster") << ", at: " << num(item.at)
          << ", width: " << num(item.width) << ", height: " << num(item.height);
      if (door) {
        out << ", open: " << (item.open ? "true" : "false");
      } else {
        out << ", bottom: " << num(item.bottom);
      }
      out << ", seed: " << item.seed << "}\n";
    }
  }
  out << "floors:\n";
  for (const RectDesc& r : w.floors) writeRect(out, r, false);
  if (!w.ceilings.empty()) {
    out << "ceilings:\n";
    for (const RectDesc& r : w.ceilings) writeRect(out, r, true);
  }
  if (!w.lights.empty()) {
    out << "lights:\n";
    for (const RectDesc& r : w.lights) writeRect(out, r, true);
  }
  if (!w.boxes.empty()) {
    out << "boxes:\n";
    for (const BoxDesc& b : w.boxes) {
      // Degrees as written by a person: a yaw of exactly 90 deg reads back bit for bit.
      const double deg = std::round(b.yaw * 180.0 / std::numbers::pi * 1e9) / 1e9;
      out << "  - {id: " << quoted(b.id) << ", kind: " << b.kind << ", center: " << point(b.center)
          << ", size: {x: " << num(b.size.x()) << ", y: " << num(b.size.y()) << ", z: " << num(b.size.z())
          << "}, yaw_deg: " << num(deg) << ", texture: " << b.texture << ", seed: " << b.seed << "}\n";
    }
  }
  if (!w.lighting.empty()) {
    out << "lighting:\n";
    for (const LightingZone& z : w.lighting) {
      out << "  - {min: " << point(z.min) << ", max: " << point(z.max) << ", gain: " << num(z.gain)
          << ", ramp: " << num(z.ramp) << "}\n";
    }
  }
  out << "path:\n";
  out << "  speed: " << num(w.path.speed) << "\n";
  out << "  turn_speed: " << num(w.path.turn_speed) << "\n";
  out << "  turn_zone: " << num(w.path.turn_zone) << "\n";
  writeWaypoints(out, w.path.waypoints, "  ");
  if (!w.routes.empty()) {
    out << "routes:\n";
    for (const RouteDesc& r : w.routes) {
      out << "  - name: " << quoted(r.name) << "\n";
      writeWaypoints(out, r.waypoints, "    ");
    }
  }
  return out.str();
}

int Scene::addTexture(const TextureSpec& spec) {
  for (std::size_t i = 0; i < textures.size(); ++i) {
    if (textures[i] == spec) return static_cast<int>(i);
  }
  textures.push_back(spec);
  return static_cast<int>(textures.size()) - 1;
}

Scene buildScene(const WorldDesc& world) {
  Scene scene;
  scene.name = world.name;
  scene.robot_radius = world.robot_radius;
  scene.path = Path(world.path.waypoints);
  scene.speeds = world.path;
  std::uint32_t poster_seed = 1000;
  for (std::size_t wi = 0; wi < world.walls.size(); ++wi) {
    const WallDesc& wall = world.walls[wi];
    const Eigen::Vector2d d = (wall.to - wall.from).normalized();
    const Eigen::Vector2d n(-d.y(), d.x());  // towards the visible side
    const std::uint32_t wall_seed = wall.texture_seed.value_or(static_cast<std::uint32_t>(wi));
    Patch p = verticalPatch(wall.from, wall.to, 0.0, wall.height,
                            scene.addTexture({textureFromName(wall.texture), wall_seed, 0, 0, 0}));
    // Texture coordinates continue along a building so plaster does not repeat at corners.
    p.tex_s = static_cast<double>(wi) * 1.37;
    p.tag = "wall";
    const float wall_shade = p.shade;
    scene.patches.push_back(p);
    addSegment(scene, wall.from, wall.to, "wall " + std::to_string(wi));
    if (wall.skirting > 0.0) {
      Patch sk = verticalPatch(wall.from + 0.012 * n, wall.to + 0.012 * n, 0.0, wall.skirting,
                               scene.addTexture({TextureKind::Skirting, 0, 0, 0, 0}));
      sk.shade = wall_shade;
      sk.tag = "skirting";
      scene.patches.push_back(sk);
    }
    if (wall.rail > 0.0) {
      Patch rail = verticalPatch(wall.from + 0.01 * n, wall.to + 0.01 * n, wall.rail, wall.rail + 0.04,
                                 scene.addTexture({TextureKind::DoorFrame, 0, 0, 0, 0}));
      rail.shade = wall_shade * 1.2f;
      rail.tag = "rail";
      scene.patches.push_back(rail);
    }
    for (const WallItem& item : wall.items) {
      const Eigen::Vector2d a = wall.from + (item.at - item.width / 2) * d;
      const Eigen::Vector2d b = wall.from + (item.at + item.width / 2) * d;
      if (item.kind == WallItem::Kind::Door) {
        const double f = 0.07;  // frame width
        Patch frame = verticalPatch(a - f * d + 0.018 * n, b + f * d + 0.018 * n, 0.0, item.height + f,
                                    scene.addTexture({TextureKind::DoorFrame, 0, 0, 0, 0}));
        frame.shade = wall_shade;
        frame.tag = "door_frame";
        scene.patches.push_back(frame);
        const TextureKind leaf_kind = item.open ? TextureKind::Opening : TextureKind::Wood;
        Patch leaf = verticalPatch(a + 0.026 * n, b + 0.026 * n, 0.0, item.height,
                                   scene.addTexture({leaf_kind, item.seed, 0, item.width, item.height}));
        leaf.shade = wall_shade;
        leaf.tag = item.open ? "door_open" : "door";
        scene.patches.push_back(leaf);
      } else {
        const std::uint32_t seed = item.seed != 0 ? item.seed : poster_seed++;
        Patch poster = verticalPatch(a + 0.008 * n, b + 0.008 * n, item.bottom, item.bottom + item.height,
                                     scene.addTexture({TextureKind::Poster, seed, 0, item.width, item.height}));
        poster.shade = std::min(1.0f, wall_shade + 0.08f);
        poster.tag = "poster";
        scene.patches.push_back(poster);
      }
    }
  }
  for (const RectDesc& r : world.floors) {
    Patch p = horizontalPatch(r, true, scene.addTexture({textureFromName(r.texture), 0, r.tile, 0, 0}));
    p.shade = 0.8f;
    p.tag = "floor";
    scene.patches.push_back(p);
  }
  for (const RectDesc& r : world.ceilings) {
    Patch p = horizontalPatch(r, false, scene.addTexture({textureFromName(r.texture), 0, r.tile, 0, 0}));
    p.shade = 0.9f;
    p.tag = "ceiling";
    scene.patches.push_back(p);
  }
  for (std::size_t i = 0; i < world.lights.size(); ++i) {
    const RectDesc& r = world.lights[i];
    Patch p = horizontalPatch(r, false,
                              scene.addTexture({textureFromName(r.texture), 0, 0, r.max.x() - r.min.x(), r.max.y() - r.min.y()}));
    p.tex_s = 0;
    p.tex_t = 0;
    p.tag = "light:" + std::to_string(i);
    scene.light_patches.push_back(static_cast<int>(scene.patches.size()));
    scene.patches.push_back(p);
  }
  for (const BoxDesc& box : world.boxes) addBox(scene, box);
  if (!world.lighting.empty()) applyLighting(scene, world.lighting);
  for (Patch& p : scene.patches) {
    const TextureSpec& t = scene.textures[static_cast<std::size_t>(p.texture)];
    p.tint = tintFor(t.kind, t.seed);
  }
  return scene;
}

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

std::vector<Segment2> boxSegments(const BoxDesc& box) {
  const double c = std::cos(box.yaw);
  const double s = std::sin(box.yaw);
  auto corner = [&](double dx, double dy) {
    return Eigen::Vector2d(box.center.x() + c * dx - s * dy, box.center.y() + s * dx + c * dy);
  };
  const double hx = box.size.x() / 2;
  const double hy = box.size.y() / 2;
  const Eigen::Vector2d q[4] = {corner(-hx, -hy), corner(hx, -hy), corner(hx, hy), corner(-hx, hy)};
  std::vector<Segment2> out;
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
