// World files: parsing and validation, scene construction, centre-line path, collisions.
#include "linenav/drivers/sim/world.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <stdexcept>

#include "linenav/core/yaml_reader.hpp"

namespace linenav::sim {

namespace {

namespace fs = std::filesystem;
using core::YamlReader;

const std::vector<std::string> kTextureNames = {"plaster", "floor_tiles", "ceiling_tiles", "wood",
                                                "door_frame", "opening", "skirting", "poster",
                                                "light", "cardboard", "cabinet", "concrete",
                                                "tabletop", "person", "radiator"};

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
  YamlReader pr = root.section("path");
  if (!root.has("path")) root.fail("path", "missing required key (the centre line for the teach run)");
  for (YamlReader& r : pr.sequence("waypoints")) {
    Eigen::Vector2d p;
    r.require("x", p.x());
    r.require("y", p.y());
    r.finish();
    if (!w.path.waypoints.empty() && (p - w.path.waypoints.back()).norm() < 0.05) {
      r.fail("x", "waypoint closer than 5 cm to the previous one");
    }
    w.path.waypoints.push_back(p);
  }
  if (w.path.waypoints.size() < 2) pr.fail("waypoints", "need at least 2 waypoints");
  pr.get("speed", w.path.speed, core::inRange(0.01, 1.2));
  pr.get("turn_speed", w.path.turn_speed, core::inRange(0.01, 1.2));
  pr.get("turn_zone", w.path.turn_zone, core::inRange(0.0, 10.0));
  pr.finish();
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

}  // namespace

const std::vector<std::string>& textureNames() { return kTextureNames; }

TextureKind textureFromName(const std::string& name) {
  for (std::size_t i = 0; i < kTextureNames.size(); ++i) {
    if (kTextureNames[i] == name) return static_cast<TextureKind>(i);
  }
  throw std::invalid_argument("unknown texture '" + name + "'");
}

std::string textureName(TextureKind kind) { return kTextureNames.at(static_cast<std::size_t>(kind)); }

WorldDesc loadWorld(const std::string& path) { return parseWorld(YamlReader::fromFile(path)); }

WorldDesc loadWorldFromString(const std::string& text, const std::string& name) {
  return parseWorld(YamlReader::fromString(text, name));
}

std::string findWorld(const std::string& name_or_path) {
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
    Patch p = verticalPatch(wall.from, wall.to, 0.0, wall.height,
                            scene.addTexture({textureFromName(wall.texture), static_cast<std::uint32_t>(wi), 0, 0, 0}));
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
