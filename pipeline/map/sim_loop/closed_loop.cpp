// SPDX-License-Identifier: MIT
// Teach and repeat in the simulated world; see closed_loop.hpp.
#include "linenav/pipeline/map/sim_loop/closed_loop.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "linenav/core/clock.hpp"
#include "linenav/drivers/sim/plot.hpp"
#include "linenav/drivers/sim/teach.hpp"

namespace linenav::sim_loop {

namespace {

constexpr double kSubstep = 0.01;  // s, kinematics integration step

Eigen::Vector2d xy(const core::Pose2& p) { return {p.x, p.y}; }

core::Timestamp stamp(double t) {
  return core::Timestamp(std::chrono::duration_cast<core::Duration>(std::chrono::duration<double>(t)));
}

}  // namespace

TeachResult teach(const sim::WorldDesc& world, const core::Intrinsics& K, const sim::CameraMount& mount,
                  const TeachOptions& options) {
  const core::Timestamp wall_start = core::now();
  const sim::Scene scene = sim::buildScene(world);
  sim::Renderer renderer(scene, K, mount);
  map::MapBuilder builder(K, options.builder);
  TeachResult out;
  sim::TeachOptions driver;
  driver.rate_hz = options.fps;
  driver.lookahead = options.lookahead;
  driver.person = options.person;
  driver.footprint = options.footprint;
  cv::Mat gray;
  const sim::TeachResult run = sim::runTeach(scene, driver, [&](const sim::TeachFrame& f) {
    renderer.render(f.sample.pose, gray);
    if (options.on_frame) options.on_frame(f.sample, gray);
    const std::optional<int> key = builder.addFrame(gray, f.sample.time_s, f.sample.pose);
    if (options.on_mapped) options.on_mapped(f.sample, builder.lastStats(), key);
    out.trajectory.push_back(f.sample.pose);
    if (options.on_progress) options.on_progress(builder.frames(), f.sample.time_s);
    return true;
  });
  out.completed = run.completed;
  out.collision = run.collision;
  out.frames = static_cast<int>(out.trajectory.size());
  out.length_m = run.distance;
  out.drive = run;
  out.map = builder.finish();
  out.seconds = core::toSeconds(core::now() - wall_start);
  return out;
}

sim::Path referencePath(const std::vector<core::Pose2>& trajectory) {
  std::vector<Eigen::Vector2d> pts;
  for (const core::Pose2& p : trajectory) {
    if (pts.empty() || (xy(p) - pts.back()).norm() >= 0.05) pts.push_back(xy(p));
  }
  if (!trajectory.empty() && (xy(trajectory.back()) - pts.back()).norm() > 1e-3) pts.push_back(xy(trajectory.back()));
  return sim::Path(std::move(pts));
}

sim::Path progressPath(const std::vector<core::Pose2>& trajectory) {
  std::vector<Eigen::Vector2d> pts;
  Eigen::Vector2d dir(1, 0);
  for (const core::Pose2& p : trajectory) {
    if (pts.empty()) {
      pts.push_back(xy(p));
      dir = {std::cos(p.theta), std::sin(p.theta)};
      continue;
    }
    const Eigen::Vector2d step = xy(p) - pts.back();
    if (step.dot(dir) >= 0.05) {
      dir = step.normalized();
      pts.push_back(xy(p));
    }
  }
  if (pts.size() < 2 && !trajectory.empty()) pts.push_back(xy(trajectory.back()) + Eigen::Vector2d(1e-3, 0));
  return sim::Path(std::move(pts));
}

core::Pose2 offsetStart(const sim::Path& reference, double along, double lateral, double heading) {
  const Eigen::Vector2d p = reference.pointAt(along);
  const sim::Path::Projection pr = reference.project(p);
  const Eigen::Vector2d left(-std::sin(pr.heading), std::cos(pr.heading));
  const Eigen::Vector2d q = p + lateral * left;
  return {q.x(), q.y(), core::wrapAngle(pr.heading + heading)};
}

RepeatResult repeat(const sim::WorldDesc& world, const core::Intrinsics& K, const sim::CameraMount& mount,
                    const map::Map& map, const sim::Path& reference, const RepeatOptions& options) {
  Navigator nav(map, options.navigator);
  sim::PerturbedView view(world, options.perturb, K, mount);
  const sim::Scene& scene = view.scene();  // with the furniture where the repeat finds it
  cv::Mat gray(K.height, K.width, CV_8UC1);

  sim::Unicycle robot(options.start);
  RepeatResult out;
  out.min_clearance_m = std::numeric_limits<double>::infinity();
  const double dt = 1.0 / options.fps;
  double sum_abs = 0.0;
  double sum_sq = 0.0;
  int counted = 0;
  bool was_lost = false;
  double lost_since = 0.0;
  double progress_t = 0.0;  // simulated time and odometer of the last progress check
  double progress_d = 0.0;
  for (double t = 0.0;; t += dt) {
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
    if (options.footprint) {
      std::vector<sim::Segment2> people;
      if (options.perturb.people > 0) {
        for (const sim::BoxDesc& b : view.people(t)) {
          for (sim::Segment2& s : sim::boxSegments(b)) people.push_back(std::move(s));
        }
      }
      out.min_clearance_m = std::min(out.min_clearance_m, sim::clearance(scene, truth, *options.footprint, people));
      if (auto c = sim::checkCollision(scene, truth, *options.footprint, people)) {
        out.collision = c;
        break;
      }
    } else {
      out.min_clearance_m = std::min(out.min_clearance_m, sim::clearance(scene, xy(truth)) - scene.robot_radius);
      if (auto c = sim::checkCollision(scene, truth)) {
        out.collision = c;
        break;
      }
    }

    const core::Timestamp r0 = core::now();
    sim::PoseSample sample;
    sample.pose = truth;
    sample.velocity = robot.velocity();
    sample.time_s = t;
    view.render(sample, gray);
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
    // A robot that stays lost, or keeps getting lost without getting anywhere, does not find
    // its way alone; the run has failed.
    if (lost && t - lost_since > options.give_up_lost_s) break;
    if (t - progress_t > options.give_up_lost_s) {
      if (robot.distance() - progress_d < 0.1) break;
      progress_t = t;
      progress_d = robot.distance();
    }
    double left = dt;
    while (left > 1e-9) {
      const double h = std::min(kSubstep, left);
      robot.step(h);
      left -= h;
    }
  }
  out.end_state = toString(nav.state());
  out.distance_m = robot.distance();
  out.remaining_m = reference.length() - reference.project(xy(robot.pose())).along;
  out.completed = out.stopped_at_end && !out.collision && out.remaining_m <= options.end_tolerance_m;
  if (counted > 0) {
    out.lateral_mean_m = sum_abs / counted;
    out.lateral_rms_m = std::sqrt(sum_sq / counted);
  }
  out.rate_hz = out.nav_seconds > 0.0 ? out.frames / out.nav_seconds : 0.0;
  return out;
}

ProbeResult probeTaught(const sim::WorldDesc& world, const core::Intrinsics& K, const sim::CameraMount& mount,
                        const map::Map& map, const std::vector<core::Pose2>& taught, const ProbeOptions& options) {
  if (options.stride < 1) throw std::invalid_argument("probeTaught: stride must be >= 1");
  Navigator nav(map, options.navigator);
  const sim::Scene scene = sim::buildScene(world);
  sim::Renderer renderer(scene, K, mount);
  cv::Mat gray(K.height, K.width, CV_8UC1);
  ProbeResult out;
  const double dt = static_cast<double>(options.stride) / options.fps;
  double t = 0.0;
  for (std::size_t i = 0; i < taught.size(); i += static_cast<std::size_t>(options.stride), t += dt) {
    const core::Pose2& p = taught[i];
    const core::Pose2 q{p.x - options.lateral * std::sin(p.theta), p.y + options.lateral * std::cos(p.theta),
                        core::wrapAngle(p.theta + options.heading)};
    renderer.render(q, gray);
    const NavStep& step = nav.feed(gray, stamp(t));
    ++out.frames;
    if (step.diag.state == NavState::navigating && step.diag.ibvs != control::IbvsStatus::too_few_lines &&
        step.diag.ibvs != control::IbvsStatus::degenerate && step.diag.ibvs != control::IbvsStatus::invalid_input) {
      ++out.usable;
    }
    if (options.on_step) options.on_step(step, q, static_cast<int>(i));
    if (step.diag.state == NavState::end_of_map) break;
  }
  return out;
}

void plotTopView(const sim::Scene& scene, const map::Map& map, const std::vector<core::Pose2>& taught,
                 const std::vector<core::Pose2>& repeated, const std::string& png_path) {
  sim::TopView top(scene, 50.0);
  top.drawPath(taught, cv::Scalar(200, 80, 0), 2);
  top.drawPath(repeated, cv::Scalar(0, 150, 0), 2);
  cv::Mat img = top.image().clone();
  for (const map::KeyImage& k : map.keyImages()) {
    if (!k.pose) continue;
    const cv::Point2f c = top.toPixel(k.pose->x, k.pose->y);
    cv::drawMarker(img, cv::Point(static_cast<int>(c.x), static_cast<int>(c.y)), cv::Scalar(0, 0, 220),
                   cv::MARKER_STAR, 9, 1, cv::LINE_AA);
  }
  if (!repeated.empty()) {
    const cv::Point2f s = top.toPixel(repeated.front().x, repeated.front().y);
    cv::circle(img, cv::Point(static_cast<int>(s.x), static_cast<int>(s.y)), 6, cv::Scalar(0, 150, 0), 2, cv::LINE_AA);
  }
  const auto text = [&](const std::string& s, int line, const cv::Scalar& colour) {
    cv::putText(img, s, {10, 18 + 18 * line}, cv::FONT_HERSHEY_SIMPLEX, 0.5, colour, 1, cv::LINE_AA);
  };
  text(scene.name + ": taught path (blue), repeated path (green, o = start)", 0, cv::Scalar(40, 40, 40));
  text("* key images: " + std::to_string(map.size()), 1, cv::Scalar(0, 0, 220));
  if (!cv::imwrite(png_path, img)) throw std::runtime_error(png_path + ": cannot write the top-view PNG");
}

}  // namespace linenav::sim_loop
