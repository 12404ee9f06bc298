// SPDX-License-Identifier: MIT
// The scripted teach driver drives the centre line at the paper's speeds without touching
// anything, its odometry drifts only as configured, and a run into a wall is reported.
#include <gtest/gtest.h>

#include <cmath>

#include "linenav/drivers/sim/teach.hpp"

namespace linenav::sim {
namespace {

TEST(TeachDriver, DrivesTheWholeCorridorAtThePapersSpeeds) {
  const Scene scene = buildScene(loadWorld(findWorld("corridor")));
  TeachOptions o;
  o.rate_hz = 5.0;
  double straight_max = 0.0, turn_max = 0.0;
  int frames = 0;
  double last_t = -1.0;
  const TeachResult r = runTeach(scene, o, [&](const TeachFrame& f) {
    EXPECT_NEAR(f.sample.time_s, frames / 5.0, 1e-6);
    last_t = f.sample.time_s;
    ++frames;
    const auto proj = scene.path.project({f.sample.pose.x, f.sample.pose.y});
    const double d = scene.path.distanceToCorner(proj.along);
    if (d > 1.3) straight_max = std::max(straight_max, f.sample.velocity.v);
    if (d < 0.7) turn_max = std::max(turn_max, f.sample.velocity.v);
    return true;
  });
  EXPECT_TRUE(r.completed);
  EXPECT_FALSE(r.collision.has_value());
  EXPECT_EQ(r.frames, frames);
  EXPECT_NEAR(straight_max, 0.15, 1e-9);
  EXPECT_LE(turn_max, 0.075 + 1e-9);
  EXPECT_GT(turn_max, 0.07);
  EXPECT_LT(r.max_lateral, 0.3) << "stays near the centre line";
  EXPECT_NEAR(r.distance, scene.path.length(), 0.6);
  // About 34 m at 0.15 m/s with slower turns: a bit over 230 s.
  EXPECT_GT(r.time_s, 225.0);
  EXPECT_LT(r.time_s, 270.0);
}

TEST(TeachDriver, RoomRunsAtPointTwoMetresPerSecond) {
  const Scene scene = buildScene(loadWorld(findWorld("room")));
  double vmax = 0.0;
  const TeachResult r = runTeach(scene, {}, [&](const TeachFrame& f) {
    vmax = std::max(vmax, f.sample.velocity.v);
    return true;
  });
  EXPECT_TRUE(r.completed);
  EXPECT_FALSE(r.collision.has_value());
  EXPECT_NEAR(vmax, 0.2, 1e-9);
}

TEST(TeachDriver, NoiselessOdometryIsGroundTruth) {
  const Scene scene = buildScene(loadWorld(findWorld("room")));
  TeachOptions o;
  o.max_frames = 200;
  const TeachResult r = runTeach(scene, o, [](const TeachFrame&) { return true; });
  EXPECT_NEAR(r.final_odometry.x, r.final_pose.x, 1e-9);
  EXPECT_NEAR(r.final_odometry.y, r.final_pose.y, 1e-9);
  EXPECT_NEAR(r.final_odometry.theta, r.final_pose.theta, 1e-9);
}

TEST(TeachDriver, OdometrySlipAndNoiseAreSeeded) {
  const Scene scene = buildScene(loadWorld(findWorld("room")));
  TeachOptions o;
  o.max_frames = 300;
  o.odometry = {0.03, -0.02, 0.01, 0.02};
  auto run = [&](std::uint64_t seed) {
    o.seed = seed;
    return runTeach(scene, o, [](const TeachFrame&) { return true; });
  };
  const TeachResult a = run(7), b = run(7), c = run(8);
  EXPECT_DOUBLE_EQ(a.final_odometry.x, b.final_odometry.x);
  EXPECT_NE(a.final_odometry.x, c.final_odometry.x);
  EXPECT_DOUBLE_EQ(a.final_pose.x, c.final_pose.x) << "noise affects odometry only";
  // 3 % slip over ~6 m shows as a drift of the order of centimetres.
  const double drift = std::hypot(a.final_odometry.x - a.final_pose.x, a.final_odometry.y - a.final_pose.y);
  EXPECT_GT(drift, 0.05);
  EXPECT_LT(drift, 0.6);
}

TEST(TeachDriver, RunIntoABoxOnThePathIsReportedAsFailure) {
  WorldDesc world = loadWorld(findWorld("corridor"));
  BoxDesc blocker;
  blocker.id = "blocker";
  blocker.center = {5.0, 0.1};
  blocker.size = {0.5, 0.5, 0.8};
  world.boxes.push_back(blocker);
  const Scene scene = buildScene(world);
  const TeachResult r = runTeach(scene, {}, [](const TeachFrame&) { return true; });
  ASSERT_TRUE(r.collision.has_value());
  EXPECT_FALSE(r.completed);
  EXPECT_EQ(r.collision->what, "box blocker");
  EXPECT_NEAR(r.final_pose.x, 5.0 - 0.25 - scene.robot_radius, 0.01) << "stops where the disc touches the box";
}

TEST(TeachDriver, StartTouchingAWallIsReportedAsFailure) {
  const Scene scene = buildScene(loadWorld(findWorld("corridor")));
  TeachOptions o;
  o.start_offset = {0.0, 0.8, 0.0};  // 0.2 m from the left wall, closer than the robot radius
  const TeachResult r = runTeach(scene, o, [](const TeachFrame&) { return true; });
  ASSERT_TRUE(r.collision.has_value());
  EXPECT_EQ(r.collision->what.rfind("wall", 0), 0u) << r.collision->what;
  EXPECT_NEAR(r.collision->distance, 0.2, 1e-9);
}

// The person-like teach (PersonTeach defaults) on the corridor: it crawls at 0.02 m/s,
// stops for seconds, pauses and jiggles back and forth in both turns and at the end, creeps
// over the last 0.15 m, and still drives the whole path without touching anything.
TEST(TeachDriver, PersonCrawlsStopsAndJigglesInTurnsAndAtTheEnd) {
  const Scene scene = buildScene(loadWorld(findWorld("corridor")));
  TeachOptions o;
  o.rate_hz = 10.0;
  o.person = PersonTeach{};
  o.person->seed = 3;
  o.footprint = Footprint{};
  const double length = scene.path.length();
  const std::vector<double>& corners = scene.path.corners();
  ASSERT_EQ(corners.size(), 2u);
  int crawling = 0;
  double longest_stop = 0.0, stop = 0.0;
  std::vector<int> reversing_near_corner(corners.size(), 0);
  int reversing_at_end = 0;
  double max_v_last = 0.0;  // on the final approach, before the jiggle at the end
  const TeachResult r = runTeach(scene, o, [&](const TeachFrame& f) {
    const double v = f.sample.velocity.v;
    const double along = scene.path.project({f.sample.pose.x, f.sample.pose.y}).along;
    if (v > 0.015 && v < 0.025) ++crawling;
    if (std::abs(v) < 1e-3 && std::abs(f.sample.velocity.omega) < 1e-3 && f.sample.time_s > 1.0) {
      stop += 0.1;
      longest_stop = std::max(longest_stop, stop);
    } else {
      stop = 0.0;
    }
    if (v < -0.01) {
      for (std::size_t k = 0; k < corners.size(); ++k) reversing_near_corner[k] += std::abs(along - corners[k]) < 1.0;
      reversing_at_end += length - along < 0.3;
    }
    if (reversing_at_end == 0 && length - along < 0.1 && v > 0) max_v_last = std::max(max_v_last, v);
    return true;
  });
  EXPECT_TRUE(r.completed);
  EXPECT_FALSE(r.collision.has_value());
  EXPECT_GE(crawling, 30) << "slow-downs to 0.02 m/s";
  EXPECT_GE(longest_stop, 2.0) << "stops of several seconds";
  for (std::size_t k = 0; k < corners.size(); ++k)
    EXPECT_GT(reversing_near_corner[k], 0) << "back and forth in turn " << k;
  EXPECT_GT(reversing_at_end, 0) << "back and forth at the end";
  EXPECT_LE(max_v_last, 0.021) << "creeps over the last metres";
  EXPECT_GE(r.reversals, 3 * 3) << "three moves in each of two turns and at the end";
  EXPECT_GT(r.stopped_s, 10.0);
  const Eigen::Vector2d end = scene.path.waypoints().back();
  EXPECT_LT((Eigen::Vector2d(r.final_pose.x, r.final_pose.y) - end).norm(), 0.1);
  EXPECT_GT(r.min_clearance, 0.15);
  // Slower than the scripted driver, by the stops and crawls.
  const TeachResult constant = runTeach(scene, {}, [](const TeachFrame&) { return true; });
  EXPECT_GT(r.time_s, constant.time_s + 30.0);
}

TEST(TeachDriver, PersonTeachIsSeeded) {
  const Scene scene = buildScene(loadWorld(findWorld("room")));
  auto run = [&](std::uint64_t seed) {
    TeachOptions o;
    o.person = PersonTeach{};
    o.person->seed = seed;
    return runTeach(scene, o, [](const TeachFrame&) { return true; });
  };
  const TeachResult a = run(5), b = run(5), c = run(6);
  EXPECT_TRUE(a.completed);
  EXPECT_DOUBLE_EQ(a.time_s, b.time_s);
  EXPECT_DOUBLE_EQ(a.final_pose.x, b.final_pose.x);
  EXPECT_NE(a.time_s, c.time_s);
}

TEST(TeachDriver, PersonWithEverythingOffDrivesLikeTheScript) {
  const Scene scene = buildScene(loadWorld(findWorld("room")));
  TeachOptions o;
  o.person = PersonTeach{};
  o.person->speed_wander = 0.0;
  o.person->slowdowns_per_10m = 0.0;
  o.person->stops_per_10m = 0.0;
  o.person->turn_pause_s = 0.0;
  o.person->end_crawl_m = 0.0;
  o.person->jitter_moves = 0;
  o.person->jitter_heading = 0.0;
  o.person->accel = 10.0;
  const TeachResult p = runTeach(scene, o, [](const TeachFrame&) { return true; });
  const TeachResult s = runTeach(scene, {}, [](const TeachFrame&) { return true; });
  EXPECT_TRUE(p.completed);
  EXPECT_EQ(p.reversals, 0);
  EXPECT_NEAR(p.time_s, s.time_s, 5.0);  // the holds before and after the end
}

}  // namespace
}  // namespace linenav::sim
