// SPDX-License-Identifier: MIT
// Issue 19 points 2-4 in closed loop, in a small world built for them
// (tests/integration/worlds/lockers.yaml): a 2 m wide L corridor whose right turn faces a row
// of eight identical lockers, with two identical doors before it, and whose route ends 1 m in
// front of a row of four identical lockers.
//
// The teach is driven like a person drives: the scripted driver's path and speeds, but the
// last 0.2 m slowed from 0.13 to 0.02 m/s and then 2 s standing still at the end (the issue's
// L corridor runs). Two maps are built from it: the key image selection's, and the same with
// every teach frame of those last 0.2 m and of the stop made a key image (the case:
// 28 of 81 key images in the last 0.15 m; the end handling must not rely on the selection
// avoiding that). Each is repeated from an offset start through linenav::Navigator, and the
// test measures on ground truth:
//   - where the robot stops: end_of_map, within 0.10 m of the taught end (point 2);
//   - the longest run of frames commanding a turn opposite to the taught one where the taught
//     path turns (point 3: at most 0.5 s), not counting frames where the robot had already
//     turned more than 0.05 rad further than the taught heading there (turning back is then
//     the right command; the run including them is printed too), and that every bridge rotated
//     the taught way (point 4).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <string>
#include <vector>

#include "linenav/drivers/sim/teach.hpp"
#include "linenav/pipeline/map/sim_loop/closed_loop.hpp"

namespace linenav::sim_loop {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kTeachFps = 6.0;        // the paper's teach rate
constexpr double kRepeatFps = 10.0;      // affordable in make test; switches need two frames
constexpr double kSlowM = 0.2;           // the teach slows down over the last 0.2 m ...
constexpr double kSlowFrom = 0.13;       // ... from 0.13 m/s ...
constexpr double kSlowTo = 0.02;         // ... to 0.02 m/s
constexpr double kStandS = 2.0;          // then stands at the end
constexpr double kWrongOmega = 0.02;     // rad/s: a command beyond noise
constexpr double kTurningRadPerM = 0.2;  // |d theta / d s| of the taught path: it turns there
constexpr double kAheadRad = 0.05;       // heading this far past the taught one: turning back is right

struct TeachSample {
  double s = 0.0;  // arc length
  core::Pose2 pose;
};

struct Taught {
  sim::WorldDesc world;
  core::Intrinsics K = sim::defaultIntrinsics();
  sim::CameraMount mount;
  std::vector<core::Pose2> trajectory;  // per teach frame
  std::vector<double> curvature;        // d theta / d s of the taught path per teach frame
  std::vector<double> along;            // of each teach frame on the reference
  sim::Path reference;
  map::Map selected;   // the key image selection's map
  map::Map dense_end;  // every frame of the slow-down and the stop a key image
  int slow_frames = 0;
};

// The driver's path at 50 Hz, then re-timed: its own speeds, except the last kSlowM slowed
// down linearly and kStandS standing still at the end.
std::vector<TeachSample> personsTeach(const sim::Scene& scene) {
  sim::TeachOptions o;
  o.rate_hz = 50.0;
  o.lookahead = 1.0;
  std::vector<TeachSample> dense;
  std::vector<double> speed;
  (void)sim::runTeach(scene, o, [&](const sim::TeachFrame& f) {
    const double s = dense.empty() ? 0.0
                                   : dense.back().s + std::hypot(f.sample.pose.x - dense.back().pose.x,
                                                                 f.sample.pose.y - dense.back().pose.y);
    dense.push_back({s, f.sample.pose});
    speed.push_back(std::max(f.sample.velocity.v, 0.02));
    return true;
  });
  const double length = dense.back().s;
  // Time at each dense sample under the person's profile.
  std::vector<double> t(dense.size(), 0.0);
  for (std::size_t i = 1; i < dense.size(); ++i) {
    const double ds = dense[i].s - dense[i - 1].s;
    const double to_end = length - dense[i].s;
    const double v = to_end < kSlowM ? kSlowTo + (kSlowFrom - kSlowTo) * to_end / kSlowM : speed[i];
    t[i] = t[i - 1] + ds / v;
  }
  std::vector<TeachSample> frames;
  const double end_t = t.back() + kStandS;
  std::size_t j = 0;
  for (double ft = 0.0; ft <= end_t + 1e-9; ft += 1.0 / kTeachFps) {
    while (j + 1 < t.size() && t[j + 1] < ft) ++j;
    if (j + 1 >= t.size()) {
      frames.push_back(dense.back());
      continue;
    }
    const double w = std::clamp((ft - t[j]) / std::max(t[j + 1] - t[j], 1e-9), 0.0, 1.0);
    const core::Pose2& a = dense[j].pose;
    const core::Pose2& b = dense[j + 1].pose;
    frames.push_back(
        {dense[j].s + w * (dense[j + 1].s - dense[j].s),
         {a.x + w * (b.x - a.x), a.y + w * (b.y - a.y), a.theta + w * core::wrapAngle(b.theta - a.theta)}});
  }
  return frames;
}

const Taught& taught() {
  static const Taught t = [] {
    Taught r;
    r.world = sim::loadWorld(sim::findWorld("tests/integration/worlds/lockers.yaml"));
    const sim::Scene scene = sim::buildScene(r.world);
    const std::vector<TeachSample> frames = personsTeach(scene);
    const double length = frames.back().s;
    sim::Renderer renderer(scene, r.K, r.mount);
    map::MapBuilderOptions bo;
    bo.keep_images = false;
    map::MapBuilder builder(r.K, bo);
    features::Extractor extractor(r.K, bo.extractor);
    cv::Mat gray;
    std::vector<map::KeyImage> slow;  // the frames of the slow-down and the stop
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const double time_s = static_cast<double>(i) / kTeachFps;
      renderer.render(frames[i].pose, gray);
      (void)builder.addFrame(gray, time_s, frames[i].pose);
      r.trajectory.push_back(frames[i].pose);
      if (length - frames[i].s < kSlowM) {
        map::KeyImage k;
        k.frame = static_cast<int>(i);
        k.time_s = time_s;
        k.pose = frames[i].pose;
        k.arc_m = frames[i].s;
        extractor.extract(gray, k.features);
        slow.push_back(std::move(k));
      }
    }
    r.selected = builder.finish();
    r.slow_frames = static_cast<int>(slow.size());
    // The dense-end map: the selection's key images before the slow-down, then every frame.
    r.dense_end = map::Map(r.selected.intrinsics(), r.selected.params());
    for (const map::KeyImage& k : r.selected.keyImages()) {
      if (k.frame < slow.front().frame) r.dense_end.appendKeyImage(k);
    }
    for (map::KeyImage& k : slow) r.dense_end.appendKeyImage(std::move(k));
    r.reference = referencePath(r.trajectory);
    for (const core::Pose2& p : r.trajectory) r.along.push_back(r.reference.project({p.x, p.y}).along);
    // Curvature of the taught path, over +-0.1 m of arc.
    for (std::size_t i = 0; i < frames.size(); ++i) {
      std::size_t a = i;
      std::size_t b = i;
      while (a > 0 && frames[i].s - frames[a].s < 0.1) --a;
      while (b + 1 < frames.size() && frames[b].s - frames[i].s < 0.1) ++b;
      const double ds = frames[b].s - frames[a].s;
      r.curvature.push_back(ds > 0.05 ? core::wrapAngle(frames[b].pose.theta - frames[a].pose.theta) / ds : 0.0);
    }
    std::printf(
        "[lockers] teach: %zu frames over %.2f m (%d in the last %.1f m and the stop) -> %zu key images; "
        "dense-end map %zu\n",
        frames.size(), length, r.slow_frames, kSlowM, r.selected.size(), r.dense_end.size());
    return r;
  }();
  return t;
}

struct Measured {
  RepeatResult run;
  double end_error_m = 0.0;      // final position to the taught end, m
  double end_along_m = 0.0;      // along the last taught heading: < 0 short of it, > 0 past it
  double wrong_turn_s = 0.0;     // longest run commanding against the taught turn, not ahead of it
  double opposite_turn_s = 0.0;  // the same counting corrections of an over-rotation too
  int bridges = 0;
  int bridges_wrong_way = 0;
  int reverts = 0;
  std::string end_reason;
};

Measured repeatOn(const std::string& name, const map::Map& map, const NavigatorOptions& nav) {
  const Taught& t = taught();
  RepeatOptions o;
  o.start = offsetStart(t.reference, 0.5, 0.2, 6.0 * kDeg);
  o.fps = kRepeatFps;
  o.max_time_s = 200.0;
  o.navigator = nav;
  Measured m;
  double wrong_run = 0.0;
  double opposite_run = 0.0;
  // LINENAV_LOCKERS_TRACE=FILE appends one CSV row per frame (for looking into a failure).
  const char* trace_path = std::getenv("LINENAV_LOCKERS_TRACE");
  std::FILE* trace = trace_path != nullptr ? std::fopen(trace_path, "a") : nullptr;
  o.on_step = [&](const NavStep& s, const core::Pose2& truth, double t_s) {
    const double along = t.reference.project({truth.x, truth.y}).along;
    // The taught curvature where the robot is: of the teach frame nearest in arc length.
    std::size_t best = 0;
    double best_d = 1e9;
    for (std::size_t i = 0; i < t.along.size(); ++i) {
      const double d = std::abs(t.along[i] - along);
      if (d < best_d) {
        best_d = d;
        best = i;
      }
    }
    const double k = t.curvature[best];
    const bool opposite =
        std::abs(k) > kTurningRadPerM && s.command.omega * k < 0.0 && std::abs(s.command.omega) > kWrongOmega;
    // Turned further than the taught heading already: turning back is a correction.
    const bool ahead = core::wrapAngle(truth.theta - t.trajectory[best].theta) * k > kAheadRad * std::abs(k);
    opposite_run = opposite ? opposite_run + 1.0 / kRepeatFps : 0.0;
    wrong_run = opposite && !ahead ? wrong_run + 1.0 / kRepeatFps : 0.0;
    m.opposite_turn_s = std::max(m.opposite_turn_s, opposite_run);
    m.wrong_turn_s = std::max(m.wrong_turn_s, wrong_run);
    if (s.diag.bridging && s.diag.bridge_s == 0.0) {
      ++m.bridges;
      if (s.command.omega * k < 0.0) ++m.bridges_wrong_way;
    }
    if (s.diag.reverted) ++m.reverts;
    m.end_reason = toString(s.diag.end_reason);
    if (trace) {
      const NavDiagnostics& d = s.diag;
      std::fprintf(trace, "%s,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%s,%d,%d,%d,%d,%d,%d,%s,%s,%d,%.4f,%.4f,%.3f\n",
                   name.c_str(), t_s, along, truth.theta, t.trajectory[best].theta, k, s.command.v, toString(d.phase),
                   d.I_P, d.I_N, d.counts.n_P_a, d.counts.n_a_N, d.counts.n_a_NN, d.counts.n_a_N_NN,
                   map::toString(d.decision), control::toString(d.ibvs), d.ambiguous, s.command.omega, d.omega_law,
                   d.end_scale);
    }
  };
  m.run = repeat(t.world, t.K, t.mount, map, t.reference, o);
  if (trace) std::fclose(trace);
  const core::Pose2& end = t.trajectory.back();
  const core::Pose2& at = m.run.trajectory.back();
  m.end_error_m = std::hypot(at.x - end.x, at.y - end.y);
  m.end_along_m = (at.x - end.x) * std::cos(end.theta) + (at.y - end.y) * std::sin(end.theta);
  std::printf(
      "[lockers] %-22s frames %4d state %-10s (%s) stopped at end %d collision %s | end error %.3f m "
      "(along %+.3f) | longest wrong turn %.2f s (opposite %.2f s) | bridges %d (wrong way %d) | reverts %d | lost %d "
      "| "
      "after 3 m: mean %.3f max %.3f m\n",
      name.c_str(), m.run.frames, m.run.end_state.c_str(), m.end_reason.c_str(), m.run.stopped_at_end,
      m.run.collision ? m.run.collision->what.c_str() : "none", m.end_error_m, m.end_along_m, m.wrong_turn_s,
      m.opposite_turn_s, m.bridges, m.bridges_wrong_way, m.reverts, m.run.lost_events, m.run.lateral_mean_m,
      m.run.lateral_max_m);
  ::testing::Test::RecordProperty(name + "_end_error_m", std::to_string(m.end_error_m));
  ::testing::Test::RecordProperty(name + "_wrong_turn_s", std::to_string(m.wrong_turn_s));
  return m;
}

void expectTheRouteEndsWell(const Measured& m) {
  EXPECT_TRUE(m.run.stopped_at_end) << "ended " << m.run.end_state << " (" << m.end_reason << ")";
  EXPECT_FALSE(m.run.collision.has_value()) << "touched " << (m.run.collision ? m.run.collision->what : "");
  EXPECT_LE(m.end_error_m, 0.10) << "stopped " << m.end_along_m << " m along the taught end";
  EXPECT_LE(m.wrong_turn_s, 0.5) << "commanded against the taught turn for " << m.wrong_turn_s << " s";
  EXPECT_EQ(m.bridges_wrong_way, 0);
}

TEST(Lockers, TheTeachSlowedDownAndStoodAtTheEnd) {
  const Taught& t = taught();
  EXPECT_GE(t.slow_frames, 15) << "the slow-down and the stop must give many near-identical frames";
  EXPECT_GE(t.selected.size(), 5U);
  EXPECT_GT(t.dense_end.size(), t.selected.size());
  ASSERT_TRUE(t.selected.keyImages().back().arc_m.has_value());
  EXPECT_NEAR(*t.selected.keyImages().back().arc_m, t.reference.length(), 0.05);
}

TEST(Lockers, RepeatStopsAtTheTaughtEndAndNeverTurnsTheWrongWay) {
  expectTheRouteEndsWell(repeatOn("selected map", taught().selected, repeatNavigatorOptions()));
}

// With the repeated-texture filter on (navigation.ambiguity_ratio 0.8; the shipped default
// is 0, every match votes, which the selected map's repeat above runs with).
TEST(Lockers, RepeatStopsAtTheTaughtEndOnAMapWithManyKeyImagesThere) {
  NavigatorOptions nav = repeatNavigatorOptions();
  nav.navigation.ambiguity_ratio = 0.8;
  expectTheRouteEndsWell(repeatOn("dense-end map, ambiguity_ratio 0.8", taught().dense_end, nav));
}

}  // namespace
}  // namespace linenav::sim_loop
