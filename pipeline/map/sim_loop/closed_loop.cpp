// Teach and repeat in the simulated world; see closed_loop.hpp.
#include "linenav/pipeline/map/sim_loop/closed_loop.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "linenav/core/clock.hpp"

namespace linenav::sim_loop {

namespace {

constexpr double kSubstep = 0.01;  // s, kinematics integration step

Eigen::Vector2d xy(const core::Pose2& p) { return {p.x, p.y}; }

core::Timestamp stamp(double t) {
  return core::Timestamp(std::chrono::duration_cast<core::Duration>(std::chrono::duration<double>(t)));
}

// The person who drives the robot during teach: pure pursuit on the world's centre line at
// the world's speeds (slower near corners), as a careful operator would.
core::VelocityCommand teachCommand(const sim::Path& path, const sim::PathDesc& speeds, const core::Pose2& pose) {
  const sim::Path::Projection pr = path.project(xy(pose));
  const double remaining = path.length() - pr.along;
  double v = path.distanceToCorner(pr.along) < speeds.turn_zone ? speeds.turn_speed : speeds.speed;
  v = std::min(v, std::max(0.03, remaining));  // slow down over the last metre
  // A careful operator turns slowly, so the teach images change smoothly: |omega| is capped,
  // and the look-ahead grows with the turn radius this allows, so turns start early enough.
  const double max_omega = 0.15;
  const double lookahead = std::max(0.5, 1.2 * v / max_omega);
  const Eigen::Vector2d target = path.pointAt(std::min(path.length(), pr.along + lookahead));
  const Eigen::Vector2d d = target - xy(pose);
  const double alpha = core::wrapAngle(std::atan2(d.y(), d.x()) - pose.theta);
  const double omega = std::clamp(2.0 * v * std::sin(alpha) / std::max(0.2, d.norm()), -max_omega, max_omega);
  return {v, omega};
}

void stepFor(sim::Unicycle& robot, double dt) {
  double left = dt;
  while (left > 1e-9) {
    const double h = std::min(kSubstep, left);
    robot.step(h);
    left -= h;
  }
}

// People crossing the path ahead of the robot: person k crosses at arc length s_k,
// starting when the robot is `lead` metres before it, walking at `speed` across 2 m.
struct Crossing {
  double along = 0.0;
  double t0 = -1.0;
};

sim::Scene peopleScene(const sim::Path& reference, std::vector<Crossing>& crossings, double robot_along, double t) {
  sim::WorldDesc w;
  w.name = "people";
  const double lead = 2.5;
  const double speed = 0.6;
  for (std::size_t k = 0; k < crossings.size(); ++k) {
    Crossing& c = crossings[k];
    if (c.t0 < 0.0 && robot_along > c.along - lead) c.t0 = t;
    if (c.t0 < 0.0) continue;
    const double s = -1.0 + speed * (t - c.t0);  // lateral position, m
    if (s > 1.0) continue;
    const Eigen::Vector2d p0 = reference.pointAt(c.along);
    const Eigen::Vector2d p1 = reference.pointAt(std::min(reference.length(), c.along + 0.1));
    Eigen::Vector2d dir = p1 - p0;
    if (dir.norm() < 1e-9) continue;
    dir.normalize();
    const Eigen::Vector2d left(-dir.y(), dir.x());
    sim::BoxDesc b;
    b.id = "person" + std::to_string(k);
    b.kind = "person";
    b.texture = "person";
    b.center = p0 + (k % 2 == 0 ? s : -s) * left;
    b.size = Eigen::Vector3d(0.45, 0.3, 1.75);
    b.yaw = std::atan2(left.y(), left.x());
    b.seed = static_cast<std::uint32_t>(k + 1);
    w.boxes.push_back(b);
  }
  return sim::buildScene(w);
}

}  // namespace

TeachResult teach(const sim::Scene& scene, const core::Intrinsics& K, const sim::CameraMount& mount,
                  const TeachOptions& options) {
  const core::Timestamp wall_start = core::now();
  sim::Renderer renderer(scene, K, mount);
  map::MapBuilder builder(K, options.builder);
  TeachResult out;
  const sim::Path& path = scene.path;
  sim::Unicycle robot(path.start());
  cv::Mat gray;
  const double dt = 1.0 / options.fps;
  const double max_time = 4.0 * path.length() / std::max(0.01, scene.speeds.turn_speed) + 10.0;
  double t = 0.0;
  for (int frame = 0;; ++frame, t += dt) {
    const core::Pose2 truth = robot.pose();
    if (!out.collision) out.collision = sim::checkCollision(scene, truth);
    const sim::Path::Projection pr = path.project(xy(truth));
    const bool at_end = pr.along >= path.length() - 0.02;
    const core::VelocityCommand cmd = at_end ? core::VelocityCommand{} : teachCommand(path, scene.speeds, truth);
    renderer.render(truth, gray);
    if (options.on_frame) options.on_frame(frame, t, truth, cmd, gray);
    (void)builder.addFrame(gray, t, truth);
    out.trajectory.push_back(truth);
    if (options.on_progress) options.on_progress(frame, pr.along, path.length());
    if (at_end) break;
    if (t > max_time) throw std::runtime_error("teach: the driver did not reach the end of " + scene.name + "'s path");
    robot.command(cmd);
    stepFor(robot, dt);
  }
  out.frames = static_cast<int>(out.trajectory.size());
  out.length_m = robot.distance();
  out.map = builder.finish();
  out.seconds = core::toSeconds(core::now() - wall_start);
  return out;
}

sim::Path referencePath(const std::vector<core::Pose2>& trajectory) {
  std::vector<Eigen::Vector2d> pts;
  for (const core::Pose2& p : trajectory) {
    if (pts.empty() || (xy(p) - pts.back()).norm() >= 0.05) pts.push_back(xy(p));
  }
  if (!trajectory.empty() && (xy(trajectory.back()) - pts.back()).norm() > 1e-6) pts.push_back(xy(trajectory.back()));
  return sim::Path(std::move(pts));
}

core::Pose2 offsetStart(const sim::Path& reference, double along, double lateral, double heading) {
  const Eigen::Vector2d p = reference.pointAt(along);
  const sim::Path::Projection pr = reference.project(p);
  const Eigen::Vector2d left(-std::sin(pr.heading), std::cos(pr.heading));
  const Eigen::Vector2d q = p + lateral * left;
  return {q.x(), q.y(), core::wrapAngle(pr.heading + heading)};
}

RepeatResult repeat(const sim::Scene& scene, const core::Intrinsics& K, const sim::CameraMount& mount,
                    const map::Map& map, const sim::Path& reference, const RepeatOptions& options) {
  Navigator nav(map, options.navigator);
  sim::Renderer renderer(scene, K, mount);
  const Perturbations& pert = options.perturb;
  renderer.setGlobalGain(static_cast<float>(pert.gain));
  std::vector<Crossing> crossings;
  for (int k = 0; k < pert.people; ++k) {
    crossings.push_back({reference.length() * (k + 1.0) / (pert.people + 1.0), -1.0});
  }
  cv::Mat gray;
  cv::Mat blurred;
  cv::Mat noise(K.height, K.width, CV_16SC1);
  cv::Mat kernel;
  if (pert.blur_px > 1.0) {
    const int n = static_cast<int>(std::lround(pert.blur_px));
    kernel = cv::Mat::ones(1, n, CV_32F) / static_cast<float>(n);
  }

  sim::Unicycle robot(options.start);
  RepeatResult out;
  const double dt = 1.0 / options.fps;
  double t = 0.0;
  double sum_abs = 0.0;
  double sum_sq = 0.0;
  int counted = 0;
  bool was_lost = false;
  double lost_since = 0.0;
  for (;; t += dt) {
    const core::Pose2 truth = robot.pose();
    out.trajectory.push_back(truth);
    const sim::Path::Projection pr = reference.project(xy(truth));
    out.lateral.push_back(pr.lateral);
    const double driven = robot.distance();
    if (!out.converge_m && std::abs(pr.lateral) < options.converge_m) out.converge_m = driven;
    if (driven >= options.skip_m) {
      sum_abs += std::abs(pr.lateral);
      sum_sq += pr.lateral * pr.lateral;
      out.lateral_max_m = std::max(out.lateral_max_m, std::abs(pr.lateral));
      ++counted;
    }
    if (auto c = sim::checkCollision(scene, truth)) {
      out.collision = c;
      break;
    }

    const core::Timestamp r0 = core::now();
    if (!crossings.empty()) renderer.setDynamic(peopleScene(reference, crossings, pr.along, t));
    renderer.render(truth, gray);
    if (!kernel.empty()) {
      cv::filter2D(gray, blurred, -1, kernel);
      cv::swap(gray, blurred);
    }
    if (pert.noise_sigma > 0.0) {
      cv::randn(noise, 0.0, pert.noise_sigma);
      cv::add(gray, noise, gray, cv::noArray(), CV_8U);
    }
    out.render_seconds += core::toSeconds(core::now() - r0);

    const NavStep& step = nav.feed(gray, stamp(t));
    out.nav_seconds += step.diag.processing_s;
    ++out.frames;
    if (step.diag.switched) ++out.switches;
    const bool lost = step.diag.state == NavState::lost;
    if (lost && !was_lost) {
      ++out.lost_events;
      lost_since = t;
    }
    was_lost = lost;
    if (options.on_step) options.on_step(step, truth, t);
    robot.command(step.command);
    if (step.diag.state == NavState::end_of_map && step.command.v == 0.0 && robot.velocity().v == 0.0) {
      out.stopped_at_end = true;
      break;
    }
    if (t > options.max_time_s) break;
    // A robot that stays lost does not find its way alone; the run has failed.
    if (lost && t - lost_since > options.give_up_lost_s) break;
    stepFor(robot, dt);
  }
  out.end_state = toString(nav.state());
  out.distance_m = robot.distance();
  const sim::Path::Projection end = reference.project(xy(robot.pose()));
  out.remaining_m = reference.length() - end.along;
  out.completed = out.stopped_at_end && !out.collision;
  if (counted > 0) {
    out.lateral_mean_m = sum_abs / counted;
    out.lateral_rms_m = std::sqrt(sum_sq / counted);
  }
  out.rate_hz = out.nav_seconds > 0.0 ? out.frames / out.nav_seconds : 0.0;
  return out;
}

sim::WorldDesc moveFurniture(sim::WorldDesc world, double shift, double yaw) {
  for (std::size_t i = 0; i < world.boxes.size(); ++i) {
    sim::BoxDesc& b = world.boxes[i];
    if (b.kind == "pillar") continue;  // part of the building
    const double along_x = b.size.x() >= b.size.y() ? 1.0 : 0.0;
    const Eigen::Vector2d axis(std::cos(b.yaw) * along_x - std::sin(b.yaw) * (1.0 - along_x),
                               std::sin(b.yaw) * along_x + std::cos(b.yaw) * (1.0 - along_x));
    const double sign = i % 2 == 0 ? 1.0 : -1.0;
    b.center += sign * shift * axis;
    b.yaw += sign * yaw;
  }
  return world;
}

void plotTopView(const sim::Scene& scene, const map::Map& map, const std::vector<core::Pose2>& taught,
                 const std::vector<core::Pose2>& repeated, const std::string& png_path) {
  Eigen::Vector2d lo(1e9, 1e9);
  Eigen::Vector2d hi(-1e9, -1e9);
  for (const sim::Segment2& s : scene.obstacles) {
    lo = lo.cwiseMin(s.a).cwiseMin(s.b);
    hi = hi.cwiseMax(s.a).cwiseMax(s.b);
  }
  for (const core::Pose2& p : taught) {
    lo = lo.cwiseMin(xy(p));
    hi = hi.cwiseMax(xy(p));
  }
  const double margin = 0.5;
  lo -= Eigen::Vector2d(margin, margin);
  hi += Eigen::Vector2d(margin, margin);
  const double scale = std::min(60.0, 1600.0 / std::max(hi.x() - lo.x(), hi.y() - lo.y()));
  const int w = static_cast<int>((hi.x() - lo.x()) * scale);
  const int h = static_cast<int>((hi.y() - lo.y()) * scale) + 60;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  auto px = [&](const Eigen::Vector2d& p) {
    return cv::Point(static_cast<int>((p.x() - lo.x()) * scale), static_cast<int>((hi.y() - p.y()) * scale) + 60);
  };
  for (const sim::Segment2& s : scene.obstacles) cv::line(img, px(s.a), px(s.b), cv::Scalar(60, 60, 60), 2, cv::LINE_AA);
  auto polyline = [&](const std::vector<core::Pose2>& poses, const cv::Scalar& colour) {
    for (std::size_t i = 1; i < poses.size(); ++i) {
      cv::line(img, px(xy(poses[i - 1])), px(xy(poses[i])), colour, 2, cv::LINE_AA);
    }
  };
  polyline(taught, cv::Scalar(200, 80, 0));
  polyline(repeated, cv::Scalar(0, 160, 0));
  for (const map::KeyImage& k : map.keyImages()) {
    if (!k.pose) continue;
    const cv::Point c = px(xy(*k.pose));
    cv::drawMarker(img, c, cv::Scalar(0, 0, 220), cv::MARKER_STAR, 10, 1, cv::LINE_AA);
  }
  if (!repeated.empty()) cv::circle(img, px(xy(repeated.front())), 6, cv::Scalar(0, 160, 0), 2, cv::LINE_AA);
  cv::putText(img, "taught path", {10, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(200, 80, 0), 1, cv::LINE_AA);
  cv::putText(img, "repeated path (o = start)", {130, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 160, 0), 1,
              cv::LINE_AA);
  cv::putText(img, "* key images (" + std::to_string(map.size()) + ")", {360, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.55,
              cv::Scalar(0, 0, 220), 1, cv::LINE_AA);
  cv::putText(img, scene.name + ", 1 m = " + std::to_string(static_cast<int>(scale)) + " px", {10, 45},
              cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
  if (!cv::imwrite(png_path, img)) throw std::runtime_error(png_path + ": cannot write the top-view PNG");
}

}  // namespace linenav::sim_loop
