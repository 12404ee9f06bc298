// SPDX-License-Identifier: MIT
// Scripted teach driver: pure pursuit along the centre line with the paper's speed profile,
// or with a person's speed schedule (slow-downs, stops, pauses and jiggles).
#include "linenav/drivers/sim/teach.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <numbers>
#include <vector>

#include "linenav/drivers/sim/pure_pursuit.hpp"

namespace linenav::sim {

namespace {

// Draws of the person's plan: splitmix64, the same on every platform.
class Draws {
 public:
  explicit Draws(std::uint64_t seed) : state_(seed * 0x9E3779B97F4A7C15ull + 0x7F4A7C15ull) {}
  double uniform(double a, double b) {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return a + (b - a) * static_cast<double>(z >> 11) * 0x1.0p-53;
  }
  // A count with the given mean: its integer part plus one with the fractional part's odds.
  int count(double mean) {
    if (mean <= 0.0) return 0;
    const double whole = std::floor(mean);
    return static_cast<int>(whole) + (uniform(0.0, 1.0) < mean - whole ? 1 : 0);
  }

 private:
  std::uint64_t state_;
};

// One thing the driver does instead of following the path: a constant (v, omega) for a time.
struct Move {
  double v = 0.0;
  double omega = 0.0;
  double duration = 0.0;
};

// Where along the path the person does something, and what.
struct Event {
  enum class Kind { Stop, Turn } kind = Kind::Stop;
  double along = 0.0;
  std::vector<Move> moves;
};

struct Slowdown {
  double from = 0.0;
  double to = 0.0;
};

constexpr double kJitterV = 0.04;      // m/s of the back-and-forth moves
constexpr double kJitterOmega = 0.15;  // rad/s of the heading jiggle

// Back-and-forth moves (each followed by a short hold, as a hand reverses the stick).
void addJitter(std::vector<Move>& moves, const PersonTeach& p, Draws& d, bool end) {
  for (int k = 0; k < p.jitter_moves && p.jitter_m > 0.0; ++k) {
    const double a = p.jitter_m * d.uniform(0.4, 1.0);
    moves.push_back({-kJitterV, 0.0, a / kJitterV});
    moves.push_back({0.0, 0.0, d.uniform(0.3, 0.8)});
    // Forward a little more than back on the way, a little less at the end (settling in).
    const double fwd = a * (end ? d.uniform(0.7, 1.0) : d.uniform(1.0, 1.4));
    moves.push_back({kJitterV, 0.0, fwd / kJitterV});
    moves.push_back({0.0, 0.0, d.uniform(0.3, 0.8)});
  }
}

struct PersonPlan {
  std::vector<Slowdown> slowdowns;
  std::vector<Event> events;  // by `along`
  double wander_k1 = 0.0, wander_p1 = 0.0, wander_k2 = 0.0, wander_p2 = 0.0;
  std::vector<Move> end_moves;
  double extra_time = 0.0;  // time the plan adds to a constant-speed drive, s

  [[nodiscard]] double wander(double along, double amplitude) const {
    return 1.0 +
           amplitude * (0.6 * std::sin(wander_k1 * along + wander_p1) + 0.4 * std::sin(wander_k2 * along + wander_p2));
  }
};

PersonPlan planPerson(const Path& path, const PersonTeach& p) {
  Draws d(p.seed);
  PersonPlan plan;
  const double length = path.length();
  plan.wander_k1 = 2 * std::numbers::pi / d.uniform(6.0, 12.0);
  plan.wander_p1 = d.uniform(0.0, 2 * std::numbers::pi);
  plan.wander_k2 = 2 * std::numbers::pi / d.uniform(2.5, 5.0);
  plan.wander_p2 = d.uniform(0.0, 2 * std::numbers::pi);
  const double lo = std::min(1.0, length / 3);
  const double hi = std::max(lo, length - 1.0);
  const int slowdowns = d.count(p.slowdowns_per_10m * length / 10.0);
  for (int i = 0; i < slowdowns && p.crawl_v > 0.0; ++i) {
    const double s = d.uniform(lo, hi);
    const double len = d.uniform(0.1, 0.4);
    plan.slowdowns.push_back({s, s + len});
    plan.extra_time += len / p.crawl_v;
  }
  const int stops = d.count(p.stops_per_10m * length / 10.0);
  for (int i = 0; i < stops; ++i) {
    Event e;
    e.along = d.uniform(lo, hi);
    const double t = d.uniform(p.stop_min_s, std::max(p.stop_min_s, p.stop_max_s));
    e.moves.push_back({0.0, 0.0, t});
    plan.events.push_back(e);
  }
  for (double c : path.corners()) {
    Event e;
    e.kind = Event::Kind::Turn;
    e.along = std::max(0.0, c - 0.05);
    if (p.turn_pause_s > 0.0) e.moves.push_back({0.0, 0.0, p.turn_pause_s * d.uniform(0.5, 1.0)});
    if (p.jitter_heading > 0.0) {
      const double a = p.jitter_heading * d.uniform(0.5, 1.0);
      const double sign = d.uniform(0.0, 1.0) < 0.5 ? -1.0 : 1.0;
      e.moves.push_back({0.0, sign * kJitterOmega, a / kJitterOmega});
      e.moves.push_back({0.0, 0.0, d.uniform(0.2, 0.5)});
      e.moves.push_back({0.0, -sign * kJitterOmega, 2 * a / kJitterOmega});
      e.moves.push_back({0.0, 0.0, d.uniform(0.2, 0.5)});
      e.moves.push_back({0.0, sign * kJitterOmega, a / kJitterOmega});
    }
    addJitter(e.moves, p, d, false);
    plan.events.push_back(e);
  }
  std::sort(plan.events.begin(), plan.events.end(), [](const Event& a, const Event& b) { return a.along < b.along; });
  plan.end_moves.push_back({0.0, 0.0, d.uniform(0.5, 1.5)});
  addJitter(plan.end_moves, p, d, true);
  plan.end_moves.push_back({0.0, 0.0, d.uniform(1.0, 2.0)});
  auto time = [](const std::vector<Move>& moves) {
    double t = 0.0;
    for (const Move& m : moves) t += m.duration + 0.5;  // + ramps
    return t;
  };
  for (const Event& e : plan.events) plan.extra_time += time(e.moves);
  plan.extra_time += time(plan.end_moves);
  if (p.crawl_v > 0.0) plan.extra_time += p.end_crawl_m / p.crawl_v;
  return plan;
}

double clearanceOf(const Scene& scene, const core::Pose2& pose, const TeachOptions& options) {
  if (options.footprint) return clearance(scene, pose, *options.footprint);
  return clearance(scene, Eigen::Vector2d(pose.x, pose.y)) - scene.robot_radius;
}

}  // namespace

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
  // (A plain struct and a flag, not an optional: GCC 12 warns falsely on optionals of vectors.)
  const bool person = options.person.has_value();
  const PersonPlan plan = person ? planPerson(path, *options.person) : PersonPlan{};
  double max_time = options.max_time_s > 0 ? options.max_time_s
                                           : 3.0 * path.length() / std::min(speeds.speed, speeds.turn_speed) + 10;
  if (person && options.max_time_s <= 0) max_time += plan.extra_time + 60.0;
  const double frame_period = 1.0 / options.rate_hz;
  double next_frame = 0.0;
  core::VelocityCommand measured;
  double t = 0.0;
  result.min_clearance = std::numeric_limits<double>::infinity();
  // The person's state: moves in progress, the next event, the speed they hold.
  std::deque<Move> moves;
  double move_left = 0.0;
  std::size_t next_event = 0;
  bool end_started = false;
  double v_person = 0.0;
  bool moved = false;
  for (;;) {
    const core::Pose2& pose = robot.pose();
    const Path::Projection proj = path.project({pose.x, pose.y});
    result.max_lateral = std::max(result.max_lateral, std::abs(proj.lateral));
    if (t + 1e-9 >= next_frame) {
      TeachFrame f{{pose, robot.velocity(), odometry.pose(), t}, measured};
      ++result.frames;
      next_frame += frame_period;
      result.min_clearance = std::min(result.min_clearance, clearanceOf(scene, pose, options));
      if (!on_frame(f) || (options.max_frames > 0 && result.frames >= options.max_frames)) break;
    }
    if (const auto hit =
            options.footprint ? checkCollision(scene, pose, *options.footprint) : checkCollision(scene, pose)) {
      result.collision = hit;
      break;
    }
    const double remaining = path.length() - proj.along;
    if (moves.empty() && remaining < kPathEndTolerance) {
      if (!person || end_started) {
        result.completed = true;
        break;
      }
      end_started = true;
      moves.assign(plan.end_moves.begin(), plan.end_moves.end());
      move_left = moves.front().duration;
    }
    if (t > max_time) {
      result.timed_out = true;
      break;
    }
    if (person && moves.empty() && next_event < plan.events.size() && proj.along >= plan.events[next_event].along) {
      const std::vector<Move>& m = plan.events[next_event++].moves;
      moves.assign(m.begin(), m.end());
      if (!moves.empty()) move_left = moves.front().duration;
    }
    core::VelocityCommand command;
    if (!moves.empty()) {
      command = {moves.front().v, moves.front().omega};
      if (moves.front().v < 0.0 && move_left == moves.front().duration) ++result.reversals;
      move_left -= options.dt;
      if (move_left <= 0.0) {
        moves.pop_front();
        if (!moves.empty()) move_left = moves.front().duration;
      }
      v_person = std::max(0.0, command.v);
    } else {
      // Pure pursuit (pure_pursuit.hpp) at the world's speed, or the person's.
      double v = pathSpeed(path, speeds, proj);
      if (person) {
        const PersonTeach& p = *options.person;
        v *= plan.wander(proj.along, p.speed_wander);
        // Slow-downs, stops, turns and the end ahead: the person eases off in time to be at
        // the crawl (or standing) when they get there.
        auto ease = [&](double target, double distance) {
          if (distance < 0.0) return;
          v = std::min(v, std::sqrt(target * target + 2.0 * p.accel * distance));
        };
        for (const Slowdown& s : plan.slowdowns) {
          if (proj.along >= s.from && proj.along <= s.to) v = std::min(v, p.crawl_v);
          ease(p.crawl_v, s.from - proj.along);
        }
        if (next_event < plan.events.size()) ease(0.0, plan.events[next_event].along - proj.along);
        ease(p.crawl_v, remaining - p.end_crawl_m);
        if (remaining < p.end_crawl_m) v = std::min(v, p.crawl_v);
        v = std::max(v, std::min(p.crawl_v, 0.01));  // never stands still on the path by itself
        const double step = p.accel * options.dt;
        v_person = std::clamp(v, v_person - step, v_person + step);
        v = v_person;
      }
      command = pursueAt(path, pose, proj, options.lookahead, v);
    }
    robot.command(command);
    const core::VelocityCommand before = robot.velocity();
    robot.step(options.dt);
    // The unicycle drives each step at its mean speeds; the encoders see the same.
    const core::VelocityCommand after = robot.velocity();
    measured = odometry.update({0.5 * (before.v + after.v), 0.5 * (before.omega + after.omega)}, options.dt);
    t += options.dt;
    moved = moved || std::abs(after.v) > 1e-3;
    if (person && moved && std::abs(after.v) < 1e-3 && std::abs(after.omega) < 1e-3) result.stopped_s += options.dt;
  }
  result.time_s = t;
  result.distance = robot.distance();
  result.final_pose = robot.pose();
  result.final_odometry = odometry.pose();
  if (!std::isfinite(result.min_clearance)) result.min_clearance = 0.0;
  return result;
}

}  // namespace linenav::sim
