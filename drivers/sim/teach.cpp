// Scripted teach driver: pure pursuit along the centre line with the paper's speed profile.
#include "linenav/drivers/sim/teach.hpp"

#include <algorithm>
#include <cmath>

#include "linenav/drivers/sim/pure_pursuit.hpp"

namespace linenav::sim {

WheelOdometry::WheelOdometry(core::Pose2 start, OdometryNoise noise, std::uint64_t seed)
    : pose_(start), noise_(noise), rng_(seed * 0x9E3779B97F4A7C15ull + 0x51) {}

core::VelocityCommand WheelOdometry::update(core::VelocityCommand actual, double dt) {
  core::VelocityCommand m;
  m.v = actual.v * (1.0 + noise_.slip_v) + (noise_.sigma_v > 0 ? noise_.sigma_v * gauss_(rng_) : 0.0);
  m.omega = actual.omega * (1.0 + noise_.slip_omega) + (noise_.sigma_omega > 0 ? noise_.sigma_omega * gauss_(rng_) : 0.0);
  pose_ = integrateArc(pose_, m.v, m.omega, dt);
  return m;
}

TeachResult runTeach(const Scene& scene, const TeachOptions& options,
                     const std::function<bool(const TeachFrame&)>& on_frame) {
  TeachResult result;
  const Path& path = scene.path;
  core::Pose2 start = path.start();
  {
    const double c = std::cos(start.theta), s = std::sin(start.theta);
    start.x += c * options.start_offset.x - s * options.start_offset.y;
    start.y += s * options.start_offset.x + c * options.start_offset.y;
    start.theta = core::wrapAngle(start.theta + options.start_offset.theta);
  }
  Unicycle robot(start);
  WheelOdometry odometry(start, options.odometry, options.seed);
  const PathDesc& speeds = scene.speeds;
  const double max_time =
      options.max_time_s > 0 ? options.max_time_s : 3.0 * path.length() / std::min(speeds.speed, speeds.turn_speed) + 10;
  const double frame_period = 1.0 / options.rate_hz;
  double next_frame = 0.0;
  core::VelocityCommand measured;
  double t = 0.0;
  for (;;) {
    const core::Pose2& pose = robot.pose();
    const Path::Projection proj = path.project({pose.x, pose.y});
    result.max_lateral = std::max(result.max_lateral, std::abs(proj.lateral));
    if (t + 1e-9 >= next_frame) {
      TeachFrame f{{pose, robot.velocity(), odometry.pose(), t}, measured};
      ++result.frames;
      next_frame += frame_period;
      if (!on_frame(f) || (options.max_frames > 0 && result.frames >= options.max_frames)) break;
    }
    if (const auto hit = checkCollision(scene, pose)) {
      result.collision = hit;
      break;
    }
    const double remaining = path.length() - proj.along;
    if (remaining < kPathEndTolerance) {
      result.completed = true;
      break;
    }
    if (t > max_time) {
      result.timed_out = true;
      break;
    }
    robot.command(pursue(path, speeds, pose, proj, options.lookahead));
    const core::VelocityCommand before = robot.velocity();
    robot.step(options.dt);
    // The unicycle drives each step at its mean speeds; the encoders see the same.
    const core::VelocityCommand after = robot.velocity();
    measured = odometry.update({0.5 * (before.v + after.v), 0.5 * (before.omega + after.omega)}, options.dt);
    t += options.dt;
  }
  result.time_s = t;
  result.distance = robot.distance();
  result.final_pose = robot.pose();
  result.final_odometry = odometry.pose();
  return result;
}

}  // namespace linenav::sim
