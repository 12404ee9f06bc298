// SPDX-License-Identifier: MIT
// ObstacleGovernor: its state machine on scripted sonar ranges (clear, slowing, blocked,
// waiting, resuming with the ramp), what it must never do (raise speed, reverse, rotate
// near something), silent and garbage sonar; and a closed loop with the simulated sonar
// of the Pioneer 3-DX ring, where a person stands in the path and then leaves.
#include "linenav/control/obstacle_governor.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "linenav/drivers/pioneer/model.hpp"
#include "linenav/drivers/sim/kinematics.hpp"
#include "linenav/drivers/sim/pioneer/sim_sonar.hpp"
#include "linenav/drivers/sim/world.hpp"

namespace linenav::control {
namespace {

using core::Timestamp;

ObstacleGeometry p3dx() {
  const pioneer::ModelParams m;
  ObstacleGeometry g;
  for (const pioneer::SonarTransducer& t : m.sonar) g.sonar.push_back({t.x, t.y, t.heading});
  g.front_count = static_cast<std::size_t>(m.sonar_front_count);
  g.cone = m.sonar_cone_rad;
  g.max_range = m.sonar_max_range_m;
  g.length_front = m.length_front_m;
  g.half_width = m.width_m / 2;
  g.radius = m.radius_m;
  return g;
}

Timestamp at(double s) {
  return Timestamp{} + std::chrono::seconds(1000) + core::fromSeconds(s);
}

// Sonar ranges as the driver's RobotState holds them.
struct Ranges {
  std::array<double, 16> r{};
  std::array<Timestamp, 16> t{};
  Ranges() { r.fill(5.0); }
  void fire(double now, double range = 5.0) {  // every transducer reports `range`
    for (std::size_t i = 0; i < 16; ++i) {
      r[i] = range;
      t[i] = at(now);
    }
  }
  void set(std::size_t i, double range, double now) {
    r[i] = range;
    t[i] = at(now);
  }
  [[nodiscard]] ObstacleInput input(double now, std::uint8_t bumpers = 0) const { return {r, t, bumpers, at(now)}; }
};

const core::VelocityCommand kAhead{0.15, 0.0};

TEST(ObstacleGovernor, ParametersNameTheFieldAtFault) {
  ObstacleGovernorParams p;
  EXPECT_FALSE(p.validate().has_value()) << *p.validate();
  p.stop_distance = -0.1;
  ASSERT_TRUE(p.validate().has_value());
  EXPECT_NE(p.validate()->find("obstacle.stop_distance = -0.1"), std::string::npos) << *p.validate();
  p = {};
  p.slow_distance = p.stop_distance;
  ASSERT_TRUE(p.validate().has_value());
  EXPECT_NE(p.validate()->find("obstacle.slow_distance"), std::string::npos);
  p = {};
  p.silent_timeout_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(p.validate()->find("obstacle.silent_timeout_s"), std::string::npos);
  p = {};
  p.cone_spread = 1.5;
  EXPECT_NE(p.validate()->find("obstacle.cone_spread"), std::string::npos);
  p.cone_spread = 0.5;
  p.resume_accel = 0.0;
  EXPECT_THROW(ObstacleGovernor(p, p3dx()), std::invalid_argument);
  ObstacleGeometry g = p3dx();
  g.front_count = 17;
  EXPECT_THROW(ObstacleGovernor({}, g), std::invalid_argument);
  EXPECT_THROW(ObstacleGovernor({}, ObstacleGeometry{}), std::invalid_argument) << "no sonar";
}

TEST(ObstacleGovernor, NothingInTheWayPassesTheCommandUnchanged) {
  ObstacleGovernor gov({}, p3dx());
  Ranges s;
  s.fire(0.0);
  const GovernorOutput o = gov.update({0.15, 0.08}, s.input(0.05));
  EXPECT_EQ(o.status.state, ObstacleState::clear);
  EXPECT_DOUBLE_EQ(o.command.v, 0.15);
  EXPECT_DOUBLE_EQ(o.command.omega, 0.08);
  EXPECT_EQ(o.status.transducer, -1);
}

TEST(ObstacleGovernor, SlowsForAnEchoAheadKeepingTheCurvature) {
  ObstacleGovernor gov({}, p3dx());
  Ranges s;
  s.fire(0.0);
  s.set(3, 0.9, 0.0);  // 10 deg left of ahead: about 0.85 m of gap
  const GovernorOutput o = gov.update({0.15, 0.01}, s.input(0.05));
  EXPECT_EQ(o.status.state, ObstacleState::slowing);
  EXPECT_EQ(o.status.transducer, 3);
  EXPECT_DOUBLE_EQ(o.status.nearest_range, 0.9);
  EXPECT_GT(o.status.nearest_gap, 0.6);
  EXPECT_LT(o.status.nearest_gap, 0.9);
  EXPECT_GT(o.command.v, 0.0);
  EXPECT_LT(o.command.v, 0.15);
  EXPECT_NEAR(o.command.omega / o.command.v, 0.01 / 0.15, 1e-12) << "same arc, slower";
  // Nearer is slower.
  ObstacleGovernor gov2({}, p3dx());
  s.set(3, 0.75, 0.0);
  EXPECT_LT(gov2.update({0.15, 0.01}, s.input(0.05)).command.v, o.command.v);
}

TEST(ObstacleGovernor, EchoesBesideTheCorridorAreIgnored) {
  ObstacleGovernor gov({}, p3dx());
  Ranges s;
  s.fire(0.0);
  s.set(0, 0.4, 0.0);   // a wall 0.54 m to the left (transducer 0 looks left)
  s.set(7, 0.4, 0.0);   // and one on the right
  s.set(11, 0.3, 0.0);  // something close behind
  const GovernorOutput o = gov.update(kAhead, s.input(0.05));
  EXPECT_EQ(o.status.state, ObstacleState::clear);
  EXPECT_DOUBLE_EQ(o.command.v, 0.15);
}

TEST(ObstacleGovernor, TheCorridorFollowsTheArc) {
  // Transducer 3 hears something 1 m away, slightly left of straight ahead: in the way when
  // driving straight or on a gentle left arc (3 m radius), beside the arc when turning
  // right on a 1 m radius.
  Ranges s;
  s.fire(0.0);
  s.set(3, 1.0, 0.0);
  ObstacleGovernor straight({}, p3dx());
  EXPECT_EQ(straight.update({0.15, 0.0}, s.input(0.05)).status.state, ObstacleState::slowing);
  ObstacleGovernor right({}, p3dx());
  EXPECT_EQ(right.update({0.15, -0.15}, s.input(0.05)).status.state, ObstacleState::clear);
  ObstacleGovernor left({}, p3dx());
  EXPECT_EQ(left.update({0.15, 0.05}, s.input(0.05)).status.state, ObstacleState::slowing);
}

TEST(ObstacleGovernor, StopsBeforeTheMinimumWaitsAndResumesWithTheRamp) {
  ObstacleGovernorParams p;
  ObstacleGovernor gov(p, p3dx());
  Ranges s;
  double t = 0.0;
  s.fire(t);
  s.set(3, 0.45, t);
  s.set(4, 0.45, t);  // gap ~0.39 m < stop_distance 0.45
  GovernorOutput o = gov.update(kAhead, s.input(t));
  EXPECT_EQ(o.status.state, ObstacleState::blocked);
  EXPECT_EQ(o.status.reason, BlockReason::obstacle);
  EXPECT_EQ(o.command.v, 0.0);
  EXPECT_EQ(o.command.omega, 0.0);
  EXPECT_EQ(gov.counters().blocks, 1u);
  // The person stays 10 s: the robot waits, and says how long.
  for (; t < 10.0; t += 0.1) {
    s.fire(t, 5.0);
    s.set(3, 0.45, t);
    o = gov.update(kAhead, s.input(t));
    ASSERT_EQ(o.status.state, ObstacleState::blocked) << t;
    ASSERT_EQ(o.command.v, 0.0);
  }
  EXPECT_NEAR(o.status.blocked_s, 9.9, 0.11);
  EXPECT_EQ(o.status.clear_s, 0.0);
  // Half a step back is not clear: within stop + resume distance it keeps waiting.
  s.fire(t, 5.0);
  s.set(3, 0.6, t);  // gap ~0.53 m < 0.45 + 0.20
  o = gov.update(kAhead, s.input(t));
  EXPECT_EQ(o.status.state, ObstacleState::blocked);
  EXPECT_EQ(o.status.clear_s, 0.0);
  // Gone: clear for resume_delay_s before moving, then the cap ramps at resume_accel.
  const double gone = t + 0.1;
  double resumed_at = -1.0;
  double previous_v = 0.0;
  for (int k = 0; k < 100; ++k) {
    t = gone + 0.05 * k;
    s.fire(t, 5.0);
    o = gov.update(kAhead, s.input(t));
    if (o.status.state != ObstacleState::blocked && resumed_at < 0.0) resumed_at = t;
    if (resumed_at < 0.0) {
      EXPECT_EQ(o.command.v, 0.0);
      EXPECT_NEAR(o.status.clear_s, 0.05 * k, 1e-6);
    } else {
      EXPECT_LE(o.command.v, p.resume_accel * (t - resumed_at) + 1e-9) << "ramp at " << t;
      EXPECT_GE(o.command.v, previous_v - 1e-12) << "the ramp only rises";
    }
    previous_v = o.command.v;
  }
  ASSERT_GT(resumed_at, 0.0) << "never resumed";
  std::printf("resumed %.2f s after the way cleared (resume_delay_s %.1f)\n", resumed_at - gone, p.resume_delay_s);
  EXPECT_GE(resumed_at - gone, p.resume_delay_s - 1e-6);
  EXPECT_LE(resumed_at - gone, p.resume_delay_s + 0.05 + 1e-6);
  EXPECT_DOUBLE_EQ(o.command.v, 0.15) << "ramp finished";
  EXPECT_FALSE(o.status.resuming);
}

TEST(ObstacleGovernor, StopsEarlierWhenFaster) {
  // At 0.6 m/s the braking distance and reaction travel push the stop point out.
  ObstacleGovernor gov({}, p3dx());
  Ranges s;
  s.fire(0.0);
  for (int k = 0; k < 3; ++k) (void)gov.update({0.6, 0.0}, s.input(0.1 * k));
  s.set(3, 1.2, 0.3);  // gap ~1.1 m: > stop_distance, < 0.45 + 0.6 * 0.35 + 0.36 / 0.6
  EXPECT_EQ(gov.update({0.6, 0.0}, s.input(0.3)).status.state, ObstacleState::blocked);
}

TEST(ObstacleGovernor, NeverRaisesNeverReversesOnAnyInput) {
  ObstacleGovernor gov({}, p3dx());
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> range(-1.0, 7.0);
  std::uniform_real_distribution<double> v(-0.5, 1.0);
  std::uniform_real_distribution<double> w(-1.0, 1.0);
  std::uniform_int_distribution<int> coin(0, 9);
  Ranges s;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int k = 0; k < 20000; ++k) {
    const double t = 0.05 * k;
    for (std::size_t i = 0; i < 16; ++i) {
      if (coin(rng) < 3) s.set(i, coin(rng) == 0 ? nan : range(rng), t);
    }
    const core::VelocityCommand in{coin(rng) == 0 ? 0.0 : v(rng), w(rng)};
    const GovernorOutput o = gov.update(in, s.input(t, coin(rng) == 0 ? 1 : 0));
    ASSERT_GE(o.command.v, 0.0) << k;
    ASSERT_LE(o.command.v, std::max(in.v, 0.0)) << k;
    ASSERT_LE(std::abs(o.command.omega), std::abs(in.omega)) << k;
    if (in.v < 0.0) {
      ASSERT_EQ(o.command.omega, 0.0) << "a reverse command does not become a rotation";
    }
    if (o.status.state == ObstacleState::blocked) {
      ASSERT_EQ(o.command.v, 0.0);
    }
  }
  EXPECT_GT(gov.counters().garbage_readings, 0u);
  std::printf("20000 random cycles: %llu readings, %llu garbage, %llu blocks, %llu rotations refused\n",
              static_cast<unsigned long long>(gov.counters().readings),
              static_cast<unsigned long long>(gov.counters().garbage_readings),
              static_cast<unsigned long long>(gov.counters().blocks),
              static_cast<unsigned long long>(gov.counters().rotations_refused));
}

TEST(ObstacleGovernor, RotatesInPlaceOnlyWhenNothingIsWithinRadiusPlusMargin) {
  Ranges s;
  s.fire(0.0);
  ObstacleGovernor free({}, p3dx());
  GovernorOutput o = free.update({0.0, 0.5}, s.input(0.05));
  EXPECT_DOUBLE_EQ(o.command.omega, 0.5);
  EXPECT_FALSE(o.status.rotation_refused);
  // Something 0.2 m off the right side (transducer 7 at y = -0.136): 0.34 m from the
  // rotation centre, inside 0.25 + 0.10.
  s.set(7, 0.2, 0.0);
  ObstacleGovernor near({}, p3dx());
  o = near.update({0.0, 0.5}, s.input(0.05));
  EXPECT_EQ(o.command.omega, 0.0);
  EXPECT_EQ(o.command.v, 0.0);
  EXPECT_TRUE(o.status.rotation_refused);
  EXPECT_EQ(near.counters().rotations_refused, 1u);
  // 0.5 m away it may turn, even while blocked by something ahead.
  s.set(7, 0.5, 0.0);
  s.set(3, 0.4, 0.0);
  ObstacleGovernor blocked({}, p3dx());
  o = blocked.update({0.0, 0.5}, s.input(0.05));
  EXPECT_EQ(o.status.state, ObstacleState::blocked);
  EXPECT_DOUBLE_EQ(o.command.omega, 0.5);
  // But a forward arc while blocked does not become a turn on the spot.
  o = blocked.update({0.15, 0.5}, s.input(0.1));
  EXPECT_EQ(o.command.v, 0.0);
  EXPECT_EQ(o.command.omega, 0.0);
}

TEST(ObstacleGovernor, FrontBumperBlocks) {
  ObstacleGovernor gov({}, p3dx());
  Ranges s;
  s.fire(0.0);
  GovernorOutput o = gov.update(kAhead, s.input(0.05, 0x04));
  EXPECT_EQ(o.status.state, ObstacleState::blocked);
  EXPECT_EQ(o.status.reason, BlockReason::bumper);
  EXPECT_EQ(o.command.v, 0.0);
  o = gov.update({0.0, 0.5}, s.input(0.1, 0x04));
  EXPECT_EQ(o.command.omega, 0.0) << "no turning against what it touches";
}

TEST(ObstacleGovernor, SilentFrontSonarStopsAfterTheTimeout) {
  ObstacleGovernorParams p;
  p.silent_timeout_s = 1.0;
  // Never a reading: blocked from the first cycle.
  {
    ObstacleGovernor gov(p, p3dx());
    const Ranges none;
    const GovernorOutput o = gov.update(kAhead, none.input(0.0));
    EXPECT_EQ(o.status.state, ObstacleState::blocked);
    EXPECT_EQ(o.status.reason, BlockReason::sonar_silent);
    EXPECT_EQ(gov.counters().silent_blocks, 1u);
  }
  // Readings stop at t = 0 (rear ones keep coming: they do not look ahead).
  ObstacleGovernor gov(p, p3dx());
  Ranges s;
  s.fire(0.0);
  double t = 0.0;
  for (int k = 0; k < 20; ++k) {  // up to 0.95 s
    t = 0.05 * k;
    for (std::size_t i = 8; i < 16; ++i) s.set(i, 5.0, t);
    const GovernorOutput o = gov.update(kAhead, s.input(t));
    ASSERT_EQ(o.status.state, ObstacleState::clear) << t;
  }
  t = 1.05;
  for (std::size_t i = 8; i < 16; ++i) s.set(i, 5.0, t);
  GovernorOutput o = gov.update(kAhead, s.input(t));
  EXPECT_EQ(o.status.state, ObstacleState::blocked);
  EXPECT_EQ(o.status.reason, BlockReason::sonar_silent);
  EXPECT_EQ(o.command.v, 0.0);
  // Readings back: resume after the delay like any block.
  for (double u = t + 0.1; u < t + 0.1 + p.resume_delay_s + 0.2; u += 0.05) {
    s.fire(u);
    o = gov.update(kAhead, s.input(u));
  }
  EXPECT_EQ(o.status.state, ObstacleState::clear);
  EXPECT_GT(o.command.v, 0.0);
}

TEST(ObstacleGovernor, GarbageRangesAreCountedAndDoNotKeepTheSonarAlive) {
  ObstacleGovernorParams p;
  p.silent_timeout_s = 0.5;
  ObstacleGovernor gov(p, p3dx());
  Ranges s;
  s.fire(0.0);
  (void)gov.update(kAhead, s.input(0.0));
  const double bad[] = {std::numeric_limits<double>::quiet_NaN(), -1.0, std::numeric_limits<double>::infinity()};
  GovernorOutput o;
  int k = 0;
  for (double t = 0.1; t < 1.0; t += 0.1, ++k) {
    for (std::size_t i = 0; i < 16; ++i) s.set(i, bad[k % 3], t);
    o = gov.update(kAhead, s.input(t));
  }
  EXPECT_EQ(gov.counters().garbage_readings, 16u * static_cast<unsigned>(k));
  EXPECT_EQ(o.status.state, ObstacleState::blocked);
  EXPECT_EQ(o.status.reason, BlockReason::sonar_silent);
  // The same stale garbage seen again is not counted again.
  const std::uint64_t before = gov.counters().garbage_readings;
  (void)gov.update(kAhead, s.input(1.05));
  EXPECT_EQ(gov.counters().garbage_readings, before);
}

TEST(ObstacleGovernor, DisabledPassesEverything) {
  ObstacleGovernorParams p;
  p.enabled = false;
  ObstacleGovernor gov(p, p3dx());
  const Ranges none;
  const GovernorOutput o = gov.update(kAhead, none.input(0.0));
  EXPECT_EQ(o.status.state, ObstacleState::disabled);
  EXPECT_DOUBLE_EQ(o.command.v, 0.15);
}

// Closed loop: the robot drives at 0.15 m/s down a 2 m wide corridor; the simulated sonar
// (sim_sonar.hpp: both arrays fire every 40 ms, readings reach the host with the next
// 100 ms SIP) hears a person 4 m ahead; control runs at 6 Hz. The person stands for
// `stand_s` and leaves. Ground truth gives the clearance (body disc of the world's robot
// radius to the person).
struct LoopResult {
  double min_clearance = 1e9;
  double stopped_at = -1.0;  // first time v = 0 after starting
  double resumed_at = -1.0;  // first time v > 0 after the person left
  double end_x = 0.0;
  bool collided = false;
  ObstacleState state_while_standing = ObstacleState::clear;
  double blocked_s_while_standing = 0.0;
};

LoopResult closedLoop(double stand_s, double person_y, std::uint32_t seed) {
  const pioneer::ModelParams model;
  sim::SonarModelParams sp;
  sp.miss_probability = 0.05;  // lost echoes happen; the governor must not drive on them
  sim::SonarModel sonar(model, sp);
  ObstacleGovernor gov({}, p3dx());
  std::vector<sim::Segment2> walls = {{{-1, -1}, {30, -1}, "wall 0"}, {{30, 1}, {-1, 1}, "wall 1"}};
  const double px = 4.0;
  std::vector<sim::Segment2> person;
  const double hx = 0.15;
  const double hy = 0.2;
  person.push_back({{px - hx, person_y - hy}, {px + hx, person_y - hy}, "person p"});
  person.push_back({{px + hx, person_y - hy}, {px + hx, person_y + hy}, "person p"});
  person.push_back({{px + hx, person_y + hy}, {px - hx, person_y + hy}, "person p"});
  person.push_back({{px - hx, person_y + hy}, {px - hx, person_y - hy}, "person p"});
  sim::Scene scene;
  scene.robot_radius = 0.26;
  scene.obstacles = person;

  sim::Unicycle robot({0.0, 0.0, 0.0});
  std::mt19937 rng(seed);
  std::array<double, 16> host_r{};
  std::array<Timestamp, 16> host_t{};
  std::vector<std::pair<std::size_t, double>> pending;
  const double dt = 0.005;
  double next_fire = 0.0;
  double next_sip = 0.0;
  double next_control = 0.0;
  LoopResult res;
  double left_at = -1.0;  // the person leaves stand_s after the robot stopped
  for (double t = 0.0; t < 200.0; t += dt) {
    const bool present = left_at < 0.0 || t < left_at;
    std::vector<sim::Segment2> heard = walls;
    if (present) heard.insert(heard.end(), person.begin(), person.end());
    if (t >= next_fire) {
      next_fire += 0.04;
      const sim::SonarModel::Firing f = sonar.fireNext();
      for (std::size_t k = 0; k < f.count; ++k) {
        pending.emplace_back(f.index[k], sonar.measure(f.index[k], robot.pose(), heard, rng));
      }
    }
    if (t >= next_sip) {
      next_sip += 0.1;
      for (const auto& [i, r] : pending) {
        host_r[i] = r;
        host_t[i] = at(t);
      }
      pending.clear();
    }
    if (t >= next_control) {
      next_control += 1.0 / 6.0;
      const GovernorOutput o = gov.update({0.15, 0.0}, {host_r, host_t, 0, at(t)});
      robot.command(o.command);
      if (left_at > 0.0 && t < left_at && t > left_at - 0.2) {
        res.state_while_standing = o.status.state;
        res.blocked_s_while_standing = o.status.blocked_s;
      }
    }
    robot.step(dt);
    const core::Pose2 pose = robot.pose();
    if (present) {
      const double c = sim::clearance(scene, {pose.x, pose.y}) - scene.robot_radius;
      res.min_clearance = std::min(res.min_clearance, c);
      res.collided = res.collided || c <= 0.0;
    }
    if (res.stopped_at < 0.0 && t > 1.0 && robot.velocity().v == 0.0) {
      res.stopped_at = t;
      left_at = t + stand_s;
    }
    if (left_at > 0.0 && t > left_at && res.resumed_at < 0.0 && robot.velocity().v > 0.0) res.resumed_at = t;
    if (pose.x > 8.0) break;
  }
  res.end_x = robot.pose().x;
  return res;
}

TEST(ObstacleGovernorClosedLoop, PersonInThePathStopsTheRobotWhichResumesWhenTheyLeave) {
  for (const std::uint32_t seed : {1u, 2u, 3u}) {
    for (const double y : {0.0, 0.25, -0.25}) {
      const LoopResult r = closedLoop(5.0, y, seed);
      std::printf(
          "seed %u, person at y %+.2f: stopped at %.2f s, clearance %.3f m, resumed %.2f s after they left, "
          "end x %.2f m\n",
          seed, y, r.stopped_at, r.min_clearance, r.resumed_at - r.stopped_at - 5.0, r.end_x);
      EXPECT_FALSE(r.collided);
      EXPECT_GE(r.min_clearance, 0.3) << "seed " << seed << " y " << y;
      ASSERT_GT(r.stopped_at, 0.0);
      EXPECT_GT(r.resumed_at, 0.0) << "never resumed";
      // Clear for resume_delay_s (2 s), plus up to a sonar ring (0.32 s) and a SIP (0.1 s)
      // to hear it, and three control periods (noticing, the delay's end, the ramp's
      // first non-zero step).
      EXPECT_LE(r.resumed_at - r.stopped_at - 5.0, 2.0 + 0.32 + 0.1 + 3.0 / 6.0 + 0.01);
      EXPECT_GT(r.end_x, 8.0) << "drove on past where the person stood";
    }
  }
}

TEST(ObstacleGovernorClosedLoop, PersonStandingStillForAMinuteKeepsTheRobotWaitingAndSaysWhy) {
  const LoopResult r = closedLoop(60.0, 0.0, 4);
  std::printf("standing 60 s: state %s, blocked for %.1f s, clearance %.3f m\n", toString(r.state_while_standing),
              r.blocked_s_while_standing, r.min_clearance);
  EXPECT_EQ(r.state_while_standing, ObstacleState::blocked);
  EXPECT_GT(r.blocked_s_while_standing, 59.0);
  EXPECT_GE(r.min_clearance, 0.3);
  EXPECT_GT(r.end_x, 8.0);
}

}  // namespace
}  // namespace linenav::control
