// SPDX-License-Identifier: MIT
// The simulated sonar against known geometry: a wall at a known distance gives each
// transducer of the Pioneer 3-DX ring the range the beam geometry says, within the noise;
// walls seen too obliquely are specular misses; people echo at any angle; the arrays fire
// in ARCOS's order.
#include "linenav/drivers/sim/pioneer/sim_sonar.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

#include "linenav/drivers/pioneer/model.hpp"
#include "linenav/drivers/sim/world.hpp"

namespace linenav::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// What the beam geometry says for a wall x = wall_x in front of a robot at the origin
// facing +x: the ray of the cone nearest the wall's normal, if its incidence echoes.
std::optional<double> expectedWallRange(const pioneer::SonarTransducer& t, double wall_x, double half_cone,
                                        double specular) {
  if (std::cos(t.heading) <= 0.0 && std::abs(t.heading) - half_cone >= std::numbers::pi / 2) return std::nullopt;
  const double incidence = std::max(std::abs(t.heading) - half_cone, 0.0);
  if (incidence > specular || incidence >= std::numbers::pi / 2) return std::nullopt;
  return (wall_x - t.x) / std::cos(incidence);
}

TEST(SimSonar, WallAtKnownDistanceGivesEachTransducerItsRange) {
  const pioneer::ModelParams model;  // P3-DX
  ASSERT_EQ(model.sonar.size(), 16u);
  ASSERT_EQ(static_cast<int>(model.sonar.size()), model.sonar_count);
  SonarModelParams params;  // noise 1 cm + 1 %
  const SonarModel sonar(model, params);
  for (const double wall_x : {0.8, 2.0, 3.5}) {
    const std::vector<Segment2> wall = {{{wall_x, -20.0}, {wall_x, 20.0}, "wall 0"}};
    std::mt19937 rng(7);
    for (std::size_t i = 0; i < 16; ++i) {
      const auto expected = expectedWallRange(model.sonar[i], wall_x, model.sonar_cone_rad / 2, params.specular_angle);
      const auto echo = sonar.echo(i, {}, wall);
      if (!expected || *expected >= model.sonar_max_range_m) {
        EXPECT_FALSE(echo.has_value()) << "transducer " << i << " at wall " << wall_x;
        EXPECT_DOUBLE_EQ(sonar.measure(i, {}, wall, rng), model.sonar_max_range_m) << "no echo reads max range";
        continue;
      }
      ASSERT_TRUE(echo.has_value()) << "transducer " << i << " at wall " << wall_x;
      EXPECT_NEAR(*echo, *expected, 1e-9) << "transducer " << i;
      // Measured: within 4 sd of the noise, over 200 readings, with the right mean.
      const double sd = params.noise_sd + params.noise_rel * *expected;
      double sum = 0.0;
      for (int k = 0; k < 200; ++k) {
        const double m = sonar.measure(i, {}, wall, rng);
        EXPECT_NEAR(m, *expected, 4 * sd + 0.001) << "transducer " << i;
        sum += m;
      }
      EXPECT_NEAR(sum / 200, *expected, 0.5 * sd) << "transducer " << i;
    }
  }
  // The figures the geometry gives for a wall 2 m ahead, stated once: the central pair
  // hears the perpendicular (2 - 0.166 m), +-30 deg the 15 deg edge ray, +-50 deg the
  // 35 deg edge ray; +-90 deg and the rear array hear nothing.
  const std::vector<Segment2> wall = {{{2.0, -20.0}, {2.0, 20.0}, "wall 0"}};
  EXPECT_NEAR(*sonar.echo(3, {}, wall), 1.834, 1e-9);
  EXPECT_NEAR(*sonar.echo(2, {}, wall), 1.852 / std::cos(15 * kDeg), 1e-9);
  EXPECT_NEAR(*sonar.echo(1, {}, wall), 1.886 / std::cos(35 * kDeg), 1e-9);
  EXPECT_FALSE(sonar.echo(0, {}, wall).has_value());
  EXPECT_FALSE(sonar.echo(11, {}, wall).has_value());
}

TEST(SimSonar, RobotPoseMovesAndTurnsTheRing) {
  const pioneer::ModelParams model;
  const SonarModel sonar(model, {});
  // The wall x = 2 seen from (0.5, 1) facing -y (theta = -90 deg): the left array now
  // faces +x, so transducer 0 (+90 deg, at y = +0.136 in the robot frame) faces the wall.
  const std::vector<Segment2> wall = {{{2.0, -20.0}, {2.0, 20.0}, "wall 0"}};
  const core::Pose2 pose{0.5, 1.0, -std::numbers::pi / 2};
  const auto r = sonar.echo(0, pose, wall);
  ASSERT_TRUE(r.has_value());
  EXPECT_NEAR(*r, 2.0 - (0.5 + 0.136), 1e-9);
  EXPECT_FALSE(sonar.echo(3, pose, wall).has_value()) << "facing along the wall: specular";
}

TEST(SimSonar, PeopleEchoAtAnyAngleAndCornersEcho) {
  const pioneer::ModelParams model;
  const SonarModel sonar(model, {});
  // A long segment across transducer 3's beam (axis 10 deg, cone -5..25 deg) whose normal
  // is at 70 deg: the cone's edge rays meet it at 75 and 45 deg of incidence, more than the
  // 40 deg that echo, and its ends are outside the beam. A wall is a specular miss there;
  // a person the same shape is heard.
  const Eigen::Vector2d mid(1.5, 0.3);
  const Eigen::Vector2d dir(std::cos(-20 * kDeg), std::sin(-20 * kDeg));
  const Segment2 wall{mid - 3.0 * dir, mid + 3.0 * dir, "wall 0"};
  const Segment2 person{wall.a, wall.b, "person p1"};
  EXPECT_FALSE(sonar.echo(3, {}, std::vector<Segment2>{wall}).has_value());
  const auto heard = sonar.echo(3, {}, std::vector<Segment2>{person});
  ASSERT_TRUE(heard.has_value());
  // The nearest point of the person inside the beam is where the 25 deg edge ray meets it.
  const Eigen::Vector2d s3(0.166, 0.027);
  const Eigen::Vector2d u(std::cos(25 * kDeg), std::sin(25 * kDeg));
  const auto cross = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); };
  EXPECT_NEAR(*heard, cross(mid - s3, dir) / cross(u, dir), 1e-9);
  // A box corner inside the beam echoes from its tip whatever its faces' angles.
  const Segment2 edge_a{{1.0, 0.0}, {1.4, 0.4}, "box b"};
  const Segment2 edge_b{{1.0, 0.0}, {1.4, -0.4}, "box b"};
  const auto tip = sonar.echo(3, {}, std::vector<Segment2>{edge_a, edge_b});
  ASSERT_TRUE(tip.has_value());
  EXPECT_NEAR(*tip, (Eigen::Vector2d(1.0, 0.0) - Eigen::Vector2d(0.166, 0.027)).norm(), 1e-9);
}

TEST(SimSonar, NearestEchoWinsAndRangeIsClampedToTheRingDown) {
  const pioneer::ModelParams model;
  SonarModelParams p;
  p.noise_sd = 0.0;
  p.noise_rel = 0.0;
  const SonarModel sonar(model, p);
  std::mt19937 rng(1);
  const std::vector<Segment2> two = {{{3.0, -5}, {3.0, 5}, "wall 0"}, {{1.2, -5}, {1.2, 5}, "wall 1"}};
  EXPECT_NEAR(sonar.measure(4, {}, two, rng), 1.2 - 0.166, 1e-3);
  const std::vector<Segment2> touching = {{{0.2, -5}, {0.2, 5}, "wall 0"}};
  EXPECT_DOUBLE_EQ(sonar.measure(4, {}, touching, rng), p.min_range);
}

TEST(SimSonar, MissesReadMaxRangeAtTheirRate) {
  const pioneer::ModelParams model;
  SonarModelParams p;
  p.miss_probability = 0.2;
  const SonarModel sonar(model, p);
  std::mt19937 rng(3);
  const std::vector<Segment2> wall = {{{2.0, -20.0}, {2.0, 20.0}, "wall 0"}};
  int misses = 0;
  for (int k = 0; k < 5000; ++k) misses += sonar.measure(3, {}, wall, rng) == model.sonar_max_range_m;
  std::printf("missed %d of 5000 at p = 0.2\n", misses);
  EXPECT_NEAR(misses / 5000.0, 0.2, 0.03);
}

TEST(SimSonar, ArraysFireTogetherEachInRingOrder) {
  const SonarModel sonar(pioneer::ModelParams{}, {});
  SonarModel s = sonar;
  for (std::size_t k = 0; k < 20; ++k) {
    const SonarModel::Firing f = s.fireNext();
    ASSERT_EQ(f.count, 2u);
    EXPECT_EQ(f.index[0], k % 8);
    EXPECT_EQ(f.index[1], 8 + k % 8);
  }
}

TEST(SimSonar, BadParametersAreRefused) {
  SonarModelParams p;
  p.miss_probability = 1.5;
  EXPECT_THROW(SonarModel(pioneer::ModelParams{}, p), std::invalid_argument);
  pioneer::ModelParams m;
  m.sonar_cone_rad = 0.0;
  EXPECT_THROW(SonarModel(m, {}), std::invalid_argument);
}

TEST(World, PeopleCollideWithTheRobot) {
  const WorldDesc world = loadWorldFromString(R"(name: person
walls:
  - {from: {x: 0, y: -1}, to: {x: 6, y: -1}}
floors:
  - {min: {x: 0, y: -1}, max: {x: 6, y: 1}}
boxes:
  - {id: p1, kind: person, center: {x: 3, y: 0}, size: {x: 0.4, y: 0.3, z: 1.7}}
path:
  waypoints:
    - {x: 0.5, y: 0}
    - {x: 5.5, y: 0}
)",
                                              "person.yaml");
  const Scene scene = buildScene(world);
  EXPECT_FALSE(checkCollision(scene, {2.0, 0.0, 0.0}).has_value());
  const auto hit = checkCollision(scene, {2.65, 0.0, 0.0});
  ASSERT_TRUE(hit.has_value());
  EXPECT_EQ(hit->what, "person p1");
}

}  // namespace
}  // namespace linenav::sim
