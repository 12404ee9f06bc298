// SPDX-License-Identifier: MIT
// Teach runs in the simulated world: a scripted driver stands in for the person who drives
// the robot along the path once. It follows the world's centre-line waypoints (pure
// pursuit) at the paper's speeds - the world file's `speed` on straight parts and
// `turn_speed` within `turn_zone` of a corner - through the accelerated unicycle, integrates
// wheel odometry with configurable slip and noise, and checks every step for collisions.
//
// With `person` set the driver drives like a person at the gamepad instead of at constant
// speed: the cruise speed wanders, it slows to a crawl (0.02 m/s) now and then, stops for a
// few seconds, creeps over the last 0.15 m, pauses in every turn and jiggles the robot back
// and forth (and its heading left and right) there and at the end. Everything is planned
// from person.seed, so the same seed gives the same recording.
//
// Guarantees: the same scene and options (seed included) give the same run; a run whose
// robot disc (or footprint, when set) touches a wall or a box stops there and reports what
// it touched; the frame callback is called at simulated times k / rate_hz, k = 0, 1, ...
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <random>

#include "linenav/drivers/sim/kinematics.hpp"
#include "linenav/drivers/sim/pose_channel.hpp"
#include "linenav/drivers/sim/world.hpp"

namespace linenav::sim {

struct OdometryNoise {
  double slip_v = 0.0;       // fractional error of the measured forward speed (0.02 = reads 2 % high)
  double slip_omega = 0.0;   // fractional error of the measured yaw rate
  double sigma_v = 0.0;      // white noise on the measured speed, m/s
  double sigma_omega = 0.0;  // white noise on the measured yaw rate, rad/s
};

// Dead reckoning from measured wheel speeds; starts at the given pose (the odometry frame
// is the world frame at the start of the run).
class WheelOdometry {
 public:
  WheelOdometry(core::Pose2 start, OdometryNoise noise, std::uint64_t seed);
  // Integrates the true (v, omega) over dt as the encoders would measure it; returns the
  // measured speeds.
  core::VelocityCommand update(core::VelocityCommand actual, double dt);
  [[nodiscard]] const core::Pose2& pose() const noexcept { return pose_; }

 private:
  core::Pose2 pose_;
  OdometryNoise noise_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> gauss_{0.0, 1.0};
};

// How a person drives a teach run (see the file comment). Defaults are what the issue
// describes of a real teach; every field can be switched off (0) on its own.
struct PersonTeach {
  std::uint64_t seed = 1;
  double speed_wander = 0.15;      // cruise speed varies smoothly by up to this fraction
  double crawl_v = 0.02;           // m/s, the speed of slow-downs and of the final approach
  double slowdowns_per_10m = 1.0;  // slow-downs to crawl_v along the route, each 0.1-0.4 m long
  double stops_per_10m = 0.5;      // stops along the route
  double stop_min_s = 2.0;         // each stop lasts between these
  double stop_max_s = 8.0;
  double turn_pause_s = 2.0;     // pause in every turn (up to this, drawn per turn)
  double end_crawl_m = 0.15;     // the last metres at crawl_v
  int jitter_moves = 3;          // back-and-forth moves in each turn and at the end
  double jitter_m = 0.05;        // their amplitude, m
  double jitter_heading = 0.08;  // rad, heading jiggle in turns (left, right, back)
  double accel = 0.15;           // m/s^2, how fast the person changes speed
};

struct TeachOptions {
  double rate_hz = 10.0;    // frame callback rate
  double dt = 0.01;         // simulation step, s
  double lookahead = 0.5;   // pure-pursuit look-ahead, m
  OdometryNoise odometry;
  std::uint64_t seed = 1;
  int max_frames = 0;       // stop after this many frames (0 = drive to the end of the path)
  double max_time_s = 0.0;  // safety stop (0 = 3 x the time the path needs at turn speed)
  core::Pose2 start_offset;  // added to the path start (x forward, y left, theta), for tests
  std::optional<PersonTeach> person;   // drive like a person (nullopt: the scripted constant speeds)
  std::optional<Footprint> footprint;  // collision check with this outline instead of the disc
};

struct TeachFrame {
  PoseSample sample;               // ground truth, true velocity, odometry, time
  core::VelocityCommand measured;  // what the encoders report
};

struct TeachResult {
  bool completed = false;             // reached the end of the path
  std::optional<Collision> collision;  // touched something: the run failed
  bool timed_out = false;
  int frames = 0;
  double time_s = 0.0;
  double distance = 0.0;
  double max_lateral = 0.0;  // largest |distance| from the centre line, m
  double min_clearance = 0.0;  // smallest distance of the robot (footprint or disc) to a solid, m
  int reversals = 0;           // back-and-forth moves driven (person)
  double stopped_s = 0.0;      // time standing still after the start (person), s
  core::Pose2 final_pose;
  core::Pose2 final_odometry;
};

// Drives the path; on_frame returns false to stop early.
TeachResult runTeach(const Scene& scene, const TeachOptions& options,
                     const std::function<bool(const TeachFrame&)>& on_frame);

}  // namespace linenav::sim
