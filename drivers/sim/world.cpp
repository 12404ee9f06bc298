// SPDX-License-Identifier: MIT
// Scene construction from a world description: the textured patches of walls, items, boxes,
// floors and ceilings, the obstacle segments, and the lighting zones applied to the patches.
#include "linenav/drivers/sim/world.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

namespace linenav::sim {

namespace {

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
  auto corner = [&](double dx, double dy) { return boxPoint(box, dx, dy); };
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
  for (Segment2& edge : boxSegments(box)) scene.obstacles.push_back(std::move(edge));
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

}  // namespace linenav::sim
