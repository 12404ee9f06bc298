// SPDX-License-Identifier: MIT
// World files: the texture names, reading a world file with its validation, finding a world
// by name, choosing a route, and writing a world back as YAML (world.hpp).
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "linenav/core/yaml_reader.hpp"
#include "linenav/drivers/sim/world.hpp"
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
  for (YamlReader& r : root.sequence("ceilings", false))
    w.ceilings.push_back(readRect(r, wall_height, "ceiling_tiles", true));
  for (YamlReader& r : root.sequence("lights", false))
    w.lights.push_back(readRect(r, wall_height - 0.01, "light", true));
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

}  // namespace

const std::vector<std::string>& textureNames() {
  return kTextureNames;
}

TextureKind textureFromName(const std::string& name) {
  for (std::size_t i = 0; i < kTextureNames.size(); ++i) {
    if (kTextureNames[i] == name) return static_cast<TextureKind>(i);
  }
  throw std::invalid_argument("unknown texture '" + name + "'");
}

std::string textureName(TextureKind kind) {
  return kTextureNames.at(static_cast<std::size_t>(kind));
}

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

}  // namespace linenav::sim
