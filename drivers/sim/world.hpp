// SPDX-License-Identifier: MIT
// The simulated world: a building described in a YAML file (conf/worlds/*.yaml) and the
// scene of textured planar patches built from it.
//
// Guarantees:
// - loadWorld() validates every field through core::YamlReader; a bad file throws
//   core::ConfigError naming file:line, the key path, the value and what was expected.
// - buildScene() turns a description into patches that are rectangles with an orthonormal
//   frame (origin = top-left corner as seen from the visible side, u = right, v = down),
//   into 2D obstacle segments for collision checking, and into the centre-line path.
// - Coordinates are world metres, z up, floor at z = 0. A wall's visible face is on the left
//   of from -> to, i.e. walls are listed walking counter-clockwise around the free space.
#pragma once

#include <Eigen/Core>

#include <array>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "linenav/core/types.hpp"

namespace linenav::sim {

// Procedural textures (texture.hpp makes the images). New kinds go at the end: the order
// is part of every texture's seed.
enum class TextureKind {
  Plaster,
  FloorTiles,
  CeilingTiles,
  Wood,
  DoorFrame,
  Opening,
  Skirting,
  Poster,
  Light,
  Cardboard,
  Cabinet,
  Concrete,
  Tabletop,
  Person,
  Radiator,
  Paint,      // smooth painted wall, its brightness from the seed (low texture)
  Blockwork,  // painted concrete blocks in stretcher bond
  WallTiles,  // ceramic wall tiles with grout lines (hospitals, washrooms)
  Locker,     // the door of one steel locker (a row of them repeats it exactly)
  Vinyl       // sheet floor without joints
};
[[nodiscard]] const std::vector<std::string>& textureNames();
[[nodiscard]] TextureKind textureFromName(const std::string& name);  // throws std::invalid_argument
[[nodiscard]] std::string textureName(TextureKind kind);

struct TextureSpec {
  TextureKind kind = TextureKind::Plaster;
  std::uint32_t seed = 0;
  double scale = 0.0;  // tile size for tiled kinds (m); 0 = the kind's default
  // Clamped (non-repeating) textures span their patch; these give its size in metres.
  double width = 0.0;
  double height = 0.0;
  bool operator==(const TextureSpec&) const = default;
};

struct WallItem {
  enum class Kind { Door, Poster };
  Kind kind = Kind::Poster;
  double at = 0.0;      // centre, distance along the wall from `from`, m
  double width = 0.6;
  double height = 0.8;
  double bottom = 1.2;  // posters; doors stand on the floor
  bool open = false;    // doors
  std::uint32_t seed = 0;
};

struct WallDesc {
  Eigen::Vector2d from{0, 0};
  Eigen::Vector2d to{1, 0};
  double height = 2.6;
  std::string texture = "plaster";
  double skirting = 0.1;  // height of the skirting board, 0 = none
  double rail = 0.0;      // height of a 4 cm dado rail along the wall, 0 = none
  // Seed of the wall's texture; walls sharing one look alike (a corridor's two sides). Absent:
  // the wall's index in the file, as before the key existed.
  std::optional<std::uint32_t> texture_seed;
  std::vector<WallItem> items;
};

struct RectDesc {  // floors, ceilings, light panels
  Eigen::Vector2d min{0, 0};
  Eigen::Vector2d max{1, 1};
  double height = 0.0;  // z of the plane
  std::string texture;
  double tile = 0.0;  // tile size, 0 = texture default
};

struct BoxDesc {  // furniture, pillars, people; a table is a top on four legs
  std::string id;
  std::string kind = "box";  // box | table | pillar | person
  Eigen::Vector2d center{0, 0};
  Eigen::Vector3d size{0.5, 0.5, 0.5};
  double yaw = 0.0;
  std::string texture = "cardboard";
  std::uint32_t seed = 0;
};

// A change of illumination: inside the axis-aligned rectangle every surface is `gain` times
// as bright (lights off or dimmer < 1, daylight from windows > 1), fading linearly to the
// normal level over `ramp` metres outside it. Zones multiply where they overlap.
struct LightingZone {
  Eigen::Vector2d min{0, 0};
  Eigen::Vector2d max{1, 1};
  double gain = 0.6;
  double ramp = 2.0;  // m
};

// A named teach route other than `path` (e.g. into a side branch, for branching maps); it
// drives at the speeds of `path`.
struct RouteDesc {
  std::string name;
  std::vector<Eigen::Vector2d> waypoints;
};

struct PathDesc {
  std::vector<Eigen::Vector2d> waypoints;
  double speed = 0.15;       // m/s on straight parts
  double turn_speed = 0.075;  // m/s near a corner of the path
  double turn_zone = 0.8;     // m: distance to a corner within which turn_speed applies
};

struct CameraMount {
  double height = 0.5;   // optical centre above the floor, m
  double delta = 0.13;   // ahead of the rotation centre (the paper's Fig. 4), m
  double tilt = 0.0;     // pitch of the optical axis, rad, positive looks up
};

struct WorldDesc {
  std::string name;
  std::string file;
  std::string description;
  double robot_radius = 0.26;  // Pioneer 3DX circumscribed radius, m
  std::vector<WallDesc> walls;
  std::vector<RectDesc> floors;
  std::vector<RectDesc> ceilings;
  std::vector<RectDesc> lights;
  std::vector<BoxDesc> boxes;
  std::vector<LightingZone> lighting;
  PathDesc path;
  std::vector<RouteDesc> routes;
  // What the world contains, for people and tables (world_gen.hpp writes it); not used by
  // the simulation.
  std::string features;
};

// Reads and validates a world file.
[[nodiscard]] WorldDesc loadWorld(const std::string& path);
[[nodiscard]] WorldDesc loadWorldFromString(const std::string& text, const std::string& name);

// Finds a world by name ("corridor") or path: a path that exists is used as is; otherwise
// NAME.yaml is looked for in $LINENAV_WORLDS, ./conf/worlds, the source tree's conf/worlds
// and the installed share/linenav/conf/worlds. Throws core::ConfigError listing where it looked.
// A generated world's address (`gen:SEED`, world_gen.hpp) is returned as is once it parses,
// and loadWorld() generates it: every place that takes a world name takes `gen:SEED` too.
[[nodiscard]] std::string findWorld(const std::string& name_or_path);

// The world with `path` replaced by the named route (its speeds kept); throws
// core::ConfigError naming the routes the world has.
[[nodiscard]] WorldDesc withRoute(WorldDesc world, const std::string& route);

// The description as a world file that loadWorldFromString() reads back to the same world
// (numbers in their shortest exact form).
[[nodiscard]] std::string worldToYaml(const WorldDesc& world);

struct Patch {
  Eigen::Vector3d origin;  // top-left corner seen from the visible side
  Eigen::Vector3d u;       // unit, to the right along the width
  Eigen::Vector3d v;       // unit, down along the height
  double width = 1.0;
  double height = 1.0;
  int texture = 0;         // index into Scene::textures
  double tex_s = 0.0;      // texture coordinate offset (m) so tiles line up across patches
  double tex_t = 0.0;
  float shade = 1.0f;      // brightness factor (orientation to the light)
  // Change of the brightness factor per metre along u and along v (lighting zones): the
  // factor at (s, t) is shade + shade_du * s + shade_dv * t.
  float shade_du = 0.0f;
  float shade_dv = 0.0f;
  std::array<float, 3> tint{1.0f, 1.0f, 1.0f};  // colour factors (B, G, R) for colour renders
  std::string tag;         // "wall", "door:2", "light:4", "box:table1", ...

  [[nodiscard]] Eigen::Vector3d normal() const { return u.cross(v); }
  [[nodiscard]] Eigen::Vector3d point(double s, double t) const { return origin + s * u + t * v; }
};

struct Segment2 {
  Eigen::Vector2d a;
  Eigen::Vector2d b;
  std::string what;  // for collision reports: "wall 3", "box table1", ...
};

// The centre line the teach driver follows; also the reference for lateral deviation.
class Path {
 public:
  Path() = default;
  explicit Path(std::vector<Eigen::Vector2d> waypoints);

  struct Projection {
    double along = 0.0;    // arc length of the closest point, m
    double lateral = 0.0;  // signed distance, positive to the left of the path direction, m
    double heading = 0.0;  // direction of the path there, rad
    Eigen::Vector2d closest{0, 0};
  };
  [[nodiscard]] Projection project(const Eigen::Vector2d& p) const;
  [[nodiscard]] Eigen::Vector2d pointAt(double along) const;
  [[nodiscard]] double length() const noexcept { return cumulative_.empty() ? 0.0 : cumulative_.back(); }
  [[nodiscard]] const std::vector<Eigen::Vector2d>& waypoints() const noexcept { return points_; }
  // Distance along the path to the nearest interior waypoint where it turns by > 20 deg.
  [[nodiscard]] double distanceToCorner(double along) const;
  // Arc lengths of those corners, in order.
  [[nodiscard]] const std::vector<double>& corners() const noexcept { return corners_; }
  [[nodiscard]] core::Pose2 start() const;

 private:
  std::vector<Eigen::Vector2d> points_;
  std::vector<double> cumulative_;
  std::vector<double> corners_;  // arc lengths of corners
};

struct Scene {
  std::string name;
  std::vector<Patch> patches;
  std::vector<TextureSpec> textures;
  std::vector<Segment2> obstacles;
  std::vector<int> light_patches;  // patch index of each light panel, in file order
  Path path;
  PathDesc speeds;
  double robot_radius = 0.26;

  int addTexture(const TextureSpec& spec);
};

[[nodiscard]] Scene buildScene(const WorldDesc& world);

// Collision of a disc of radius r at `pose` with the obstacles: the first one touched.
struct Collision {
  std::string what;
  double distance = 0.0;  // disc: centre-to-obstacle distance, m (< radius); footprint: 0
};
[[nodiscard]] std::optional<Collision> checkCollision(const Scene& scene, const core::Pose2& pose,
                                                      std::optional<double> radius = std::nullopt);
// Clearance: distance from the robot centre to the nearest obstacle, m.
[[nodiscard]] double clearance(const Scene& scene, const Eigen::Vector2d& p);

// The robot's outline on the floor, a rectangle in its own frame (x forward from the rotation
// centre, y left). The defaults are the Pioneer 3DX with its bumpers as MobileRobots give it
// (511 x 425 mm, the wheel axle 210 mm behind the front): unlike the disc above, its rear
// corners reach 0.37 m from the rotation centre, which matters when it turns near a wall.
struct Footprint {
  double front = 0.210;
  double rear = 0.301;
  double half_width = 0.2125;
  [[nodiscard]] std::array<Eigen::Vector2d, 4> corners(const core::Pose2& pose) const;  // counter-clockwise
};

// A point of the floor given in a box's own frame: (dx, dy) from its centre, x along its yaw.
[[nodiscard]] Eigen::Vector2d boxPoint(const BoxDesc& box, double dx, double dy);

// The outline of a box on the floor as four segments (what the scene's obstacles hold for
// it), for solids that are not in the scene: people walking (PerturbedView::people).
[[nodiscard]] std::vector<Segment2> boxSegments(const BoxDesc& box);

// The robot's footprint at `pose` touching or overlapping a solid: the scene's walls and
// boxes and the extra solids given (people). One solid it touches, distance 0.
[[nodiscard]] std::optional<Collision> checkCollision(const Scene& scene, const core::Pose2& pose,
                                                      const Footprint& footprint,
                                                      const std::vector<Segment2>& extra = {});
// Distance from the footprint's outline to the nearest solid, m; 0 when touching or inside.
[[nodiscard]] double clearance(const Scene& scene, const core::Pose2& pose, const Footprint& footprint,
                               const std::vector<Segment2>& extra = {});

}  // namespace linenav::sim
