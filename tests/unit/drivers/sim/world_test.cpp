// SPDX-License-Identifier: MIT
// World files: the shipped worlds have the promised shape, and bad files are refused with
// errors that name the file, the line and the field.
#include "linenav/drivers/sim/world.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "linenav/core/yaml_reader.hpp"
#include "linenav/drivers/sim/renderer.hpp"

namespace linenav::sim {
namespace {

std::string errorOf(const std::string& text) {
  try {
    (void)loadWorldFromString(text, "bad.yaml");
  } catch (const core::ConfigError& e) {
    return e.what();
  }
  return "";
}

const char* kMinimal = R"(name: tiny
walls:
  - {from: {x: 0, y: 0}, to: {x: 4, y: 0}}
floors:
  - {min: {x: 0, y: -1}, max: {x: 4, y: 1}}
path:
  waypoints:
    - {x: 0.5, y: 0}
    - {x: 3.5, y: 0}
)";

TEST(World, CorridorIsLongNarrowAndTurnsTwice) {
  const WorldDesc world = loadWorld(findWorld("corridor"));
  const Scene scene = buildScene(world);
  EXPECT_GE(scene.path.length(), 32.0);
  ASSERT_EQ(scene.path.waypoints().size(), 4u);
  int corners = 0;
  for (double s = 0.0; s <= scene.path.length(); s += 0.05) corners += scene.path.distanceToCorner(s) < 0.025;
  EXPECT_EQ(corners, 2);
  // About 2 m wide: the centre line is 1 m from the nearest wall on straight parts.
  for (double s : {3.0, 10.0, 17.0, 25.0}) {
    const Eigen::Vector2d p = scene.path.pointAt(s);
    Scene walls_only = scene;
    std::erase_if(walls_only.obstacles, [](const Segment2& o) { return o.what.rfind("wall", 0) != 0; });
    EXPECT_NEAR(clearance(walls_only, p), 1.0, 0.05) << "at " << s << " m";
  }
  int doors = 0, posters = 0, lights = 0;
  for (const Patch& p : scene.patches) {
    doors += p.tag == "door" || p.tag == "door_open";
    posters += p.tag == "poster";
    lights += p.tag.rfind("light:", 0) == 0;
  }
  EXPECT_GE(doors, 10);
  EXPECT_GE(posters, 20);
  EXPECT_GE(lights, 10);
}

TEST(World, RoomIsSixByEightWithFurnitureTableAndPillar) {
  const WorldDesc world = loadWorld(findWorld("room"));
  double min_x = 1e9, max_x = -1e9, min_y = 1e9, max_y = -1e9;
  for (const WallDesc& w : world.walls) {
    for (const Eigen::Vector2d& p : {w.from, w.to}) {
      min_x = std::min(min_x, p.x());
      max_x = std::max(max_x, p.x());
      min_y = std::min(min_y, p.y());
      max_y = std::max(max_y, p.y());
    }
  }
  EXPECT_DOUBLE_EQ(max_x - min_x, 8.0);
  EXPECT_DOUBLE_EQ(max_y - min_y, 6.0);
  int tables = 0, pillars = 0, boxes = 0;
  for (const BoxDesc& b : world.boxes) {
    tables += b.kind == "table";
    pillars += b.kind == "pillar";
    boxes += b.kind == "box";
  }
  EXPECT_EQ(tables, 1);
  EXPECT_EQ(pillars, 1);
  EXPECT_GE(boxes, 3);
}

TEST(World, TaughtPathsKeepClearOfEveryObstacle) {
  for (const char* name : {"corridor", "room"}) {
    const Scene scene = buildScene(loadWorld(findWorld(name)));
    for (double s = 0.0; s <= scene.path.length(); s += 0.1) {
      const Eigen::Vector2d p = scene.path.pointAt(s);
      EXPECT_FALSE(checkCollision(scene, {p.x(), p.y(), 0.0}).has_value()) << name << " at " << s << " m";
    }
  }
}

TEST(World, CollisionNamesTheWallTouched) {
  const Scene scene = buildScene(loadWorldFromString(kMinimal, "tiny.yaml"));
  const auto hit = checkCollision(scene, {2.0, 0.2, 0.0});
  ASSERT_TRUE(hit.has_value());
  EXPECT_EQ(hit->what, "wall 0");
  EXPECT_NEAR(hit->distance, 0.2, 1e-12);
  EXPECT_FALSE(checkCollision(scene, {2.0, 0.3, 0.0}).has_value());
}

// The footprint (Pioneer 3DX with bumpers, the axle 0.21 m behind the front) reaches
// further back and less far to the sides than the 0.26 m disc.
TEST(World, FootprintTouchesBehindWhereTheDiscDoesNotAndNotBesideWhereItDoes) {
  const Scene scene = buildScene(loadWorldFromString(kMinimal, "tiny.yaml"));  // wall 0 along y = 0
  const Footprint p3dx;
  // Facing +y with the wall 0.28 m behind: the rear bumper (0.301 m) is in the wall.
  const core::Pose2 backing{2.0, 0.28, M_PI / 2};
  EXPECT_FALSE(checkCollision(scene, backing).has_value());
  const auto hit = checkCollision(scene, backing, p3dx);
  ASSERT_TRUE(hit.has_value());
  EXPECT_EQ(hit->what, "wall 0");
  // Driving along the wall 0.24 m from it: the disc touches, the 0.2125 m half width does not.
  const core::Pose2 along{2.0, 0.24, 0.0};
  EXPECT_TRUE(checkCollision(scene, along).has_value());
  EXPECT_FALSE(checkCollision(scene, along, p3dx).has_value());
  EXPECT_NEAR(clearance(scene, along, p3dx), 0.24 - 0.2125, 1e-9);
  // Turned 90 deg in place there, the rear corner swings into the wall.
  EXPECT_TRUE(checkCollision(scene, {2.0, 0.24, M_PI / 2}, p3dx).has_value());
}

TEST(World, FootprintCollidesWithExtraSolidsSuchAsPeople) {
  const Scene scene = buildScene(loadWorldFromString(kMinimal, "tiny.yaml"));
  BoxDesc person;
  person.id = "p0";
  person.kind = "person";
  person.center = {2.5, 0.6};
  person.size = {0.3, 0.48, 1.7};
  const std::vector<Segment2> people = boxSegments(person);
  const core::Pose2 pose{2.0, 0.6, 0.0};  // front bumper at 2.21, the person's back at 2.35
  EXPECT_FALSE(checkCollision(scene, pose, Footprint{}, people).has_value());
  EXPECT_NEAR(clearance(scene, pose, Footprint{}, people), 0.14, 1e-9);
  const auto hit = checkCollision(scene, {2.2, 0.6, 0.0}, Footprint{}, people);
  ASSERT_TRUE(hit.has_value());
  EXPECT_EQ(hit->what, "person p0");
  // A solid entirely under the robot counts too.
  BoxDesc small = person;
  small.center = {2.0, 0.6};
  small.size = {0.05, 0.05, 0.3};
  EXPECT_TRUE(checkCollision(scene, pose, Footprint{}, boxSegments(small)).has_value());
}

// A lighting zone dims the walls inside it by its gain and fades over its ramp without a step
// (a step would be a false line); without zones the scene is what it was.
TEST(World, LightingZoneDimsByItsGainAndFadesWithoutAStep) {
  const std::string plain = R"(name: lit
walls:
  - {from: {x: 0, y: 1}, to: {x: -12, y: 1}, texture: paint, texture_seed: 4, skirting: 0}
floors:
  - {min: {x: -12, y: -1}, max: {x: 0, y: 1}}
path:
  waypoints:
    - {x: -11, y: -0.5}
    - {x: -1, y: -0.5}
)";
  const std::string lit = plain + "lighting:\n  - {min: {x: -8, y: -2}, max: {x: -5, y: 2}, gain: 0.5, ramp: 2}\n";
  const Scene a = buildScene(loadWorldFromString(plain, "plain.yaml"));
  const Scene b = buildScene(loadWorldFromString(lit, "lit.yaml"));
  EXPECT_GT(b.patches.size(), a.patches.size()) << "the wall and floor are cut where the light changes";
  // Looking straight at the wall (+y) from 1.5 m, at x = -6.5 (inside) and -1.5 (outside).
  const core::Intrinsics K = defaultIntrinsics();
  Renderer ra(a, K);
  Renderer rb(b, K);
  auto mean = [&](Renderer& r, double x) {
    cv::Mat img;
    r.render({x, -0.5, M_PI / 2}, img);
    return cv::mean(img(cv::Rect(300, 100, 40, 40)))[0];
  };
  EXPECT_NEAR(mean(rb, -6.5) / mean(ra, -6.5), 0.5, 0.02);
  EXPECT_NEAR(mean(rb, -1.5) / mean(ra, -1.5), 1.0, 0.01);
  // Across the zone's edge at x = -5 and into its ramp (-5 to -3) the brightness along an
  // image row changes smoothly: no column differs from its neighbour by much more than on the
  // plain wall (the view spans x = -5.6 .. -3.8).
  // Radiance before 8-bit rounding, which alone makes one-level steps along any gradient.
  const cv::Mat1f img_a = ra.renderRadiance({-4.7, -0.5, M_PI / 2}).clone();
  const cv::Mat1f img_b = rb.renderRadiance({-4.7, -0.5, M_PI / 2}).clone();
  auto maxStep = [](const cv::Mat1f& img) {
    double worst = 0.0;
    cv::Mat1f row;
    cv::reduce(img(cv::Rect(0, 90, img.cols, 60)), row, 0, cv::REDUCE_AVG, CV_32F);
    for (int x = 1; x < row.cols; ++x)
      worst = std::max(worst, static_cast<double>(std::abs(row(0, x) - row(0, x - 1))));
    return worst;
  };
  // The ramp itself adds ~0.13 gray levels per column here; a cut without the linear fade
  // would be a step of tens of levels.
  EXPECT_LT(maxStep(img_b), maxStep(img_a) + 0.4);
}

TEST(WorldErrors, LightingZoneAndRouteFieldsAreChecked) {
  std::string text = kMinimal;
  text += "lighting:\n  - {min: {x: 2, y: -1}, max: {x: 1, y: 1}, gain: 0.5}\n";
  std::string e = errorOf(text);
  EXPECT_NE(e.find("lighting[0].max"), std::string::npos) << e;
  text = kMinimal;
  text += "lighting:\n  - {min: {x: 0, y: -1}, max: {x: 1, y: 1}, gain: 0}\n";
  e = errorOf(text);
  EXPECT_NE(e.find("lighting[0].gain = 0"), std::string::npos) << e;
  text = kMinimal;
  text += "routes:\n  - {name: a, waypoints: [{x: 0.5, y: 0}]}\n";
  e = errorOf(text);
  EXPECT_NE(e.find("routes[0].waypoints: need at least 2 waypoints"), std::string::npos) << e;
}

TEST(World, PathProjectionGivesSignedLateralDeviation) {
  const Path path({{0, 0}, {10, 0}, {10, 10}});
  const auto left = path.project({4.0, 0.3});
  EXPECT_NEAR(left.along, 4.0, 1e-12);
  EXPECT_NEAR(left.lateral, 0.3, 1e-12);
  const auto right = path.project({10.2, 5.0});
  EXPECT_NEAR(right.along, 15.0, 1e-12);
  EXPECT_NEAR(right.lateral, -0.2, 1e-12);
  EXPECT_NEAR(right.heading, M_PI / 2, 1e-12);
  EXPECT_DOUBLE_EQ(path.length(), 20.0);
}

TEST(WorldErrors, MissingKeyNamesFileAndField) {
  const std::string e = errorOf("name: x\nfloors: []\npath: {waypoints: [{x: 0, y: 0}, {x: 1, y: 0}]}\n");
  EXPECT_NE(e.find("bad.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("walls"), std::string::npos) << e;
}

TEST(WorldErrors, UnknownTextureNamesTheLineAndKey) {
  std::string text = kMinimal;
  text.replace(text.find("{x: 4, y: 0}}"), 13, "{x: 4, y: 0}, texture: marble}");
  const std::string e = errorOf(text);
  EXPECT_NE(e.find("bad.yaml:3"), std::string::npos) << e;
  EXPECT_NE(e.find("walls[0].texture = marble"), std::string::npos) << e;
}

TEST(WorldErrors, TypoInKeyIsAnUnknownKey) {
  std::string text = kMinimal;
  text.replace(text.find("name: tiny"), 10, "name: tiny\nwall_hieght: 3");
  const std::string e = errorOf(text);
  EXPECT_NE(e.find("wall_hieght: unknown key"), std::string::npos) << e;
}

TEST(WorldErrors, ItemThatDoesNotFitOnItsWallIsRefused) {
  std::string text = kMinimal;
  text.replace(text.find("{x: 4, y: 0}}"), 13, "{x: 4, y: 0}, items: [{kind: door, at: 3.9}]}");
  const std::string e = errorOf(text);
  EXPECT_NE(e.find("walls[0].items[0].at"), std::string::npos) << e;
  EXPECT_NE(e.find("does not fit"), std::string::npos) << e;
}

TEST(WorldErrors, PathNeedsTwoWaypoints) {
  std::string text = kMinimal;
  text.erase(text.find("    - {x: 3.5, y: 0}\n"));
  const std::string e = errorOf(text);
  EXPECT_NE(e.find("path.waypoints: need at least 2 waypoints"), std::string::npos) << e;
}

TEST(WorldErrors, UnknownWorldNameListsWhereItLooked) {
  try {
    (void)findWorld("no_such_world");
    FAIL() << "expected an error";
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("conf/worlds/no_such_world.yaml"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace linenav::sim
