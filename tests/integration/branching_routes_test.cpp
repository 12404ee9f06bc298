// SPDX-License-Identifier: MIT
// Routes that branch, in closed loop (issue 20 points 3 and 4): in a generated corridor with a
// side branch (a T-junction the world's path passes), teach A-B straight past the junction,
// then teach a branch J-C from a place of that map (J, 1 m before the junction; the teach is
// localized in the A-B map first, Sec. II-D initial localization, and the map remembers where),
// merge the two (map_merge.hpp: two-view matches and the trifocal check), save and load the
// graph, and repeat A-B and A-C through the junction along planned routes (route_planner.hpp);
// for comparison, A-C taught in one go and repeated. Each repeat must complete within issue 19
// point 5's bounds: stopped in end_of_map within 0.10 m of the taught end, the Pioneer's
// footprint touching nothing, lateral RMS <= 3 cm after convergence (the first frame within
// 5 cm). Short arms keep it quick: A 2 m before the junction, B 1.8 m past it, C 0.8 m before
// the branch's dead end. Teach at the world's constant speeds (the person-like teach of issue 19
// does not meet the bounds yet in generated worlds, generated_worlds_test.cpp), teach at 10
// fps, repeat at 20 fps, from the taught start.
//
// Tests (one scenario run shared by both):
// - BranchingRoutes.BothRoutesMeetTheBoundsThroughTheJunction (label integration, make test):
//   the join, and the two planned repeats (A-B, A-C) within the bounds.
// - BranchingRoutes.ComparesWithASingleRouteTaughtInOneGo (label targets): also teaches and
//   repeats A-C in one go and prints the three repeats' figures side by side.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <optional>
#include <string>

#include "linenav/drivers/sim/world_gen.hpp"
#include "linenav/pipeline/map/graph.hpp"
#include "linenav/pipeline/map/localizer.hpp"
#include "linenav/pipeline/map/map_merge.hpp"
#include "linenav/pipeline/map/map_store.hpp"
#include "linenav/pipeline/map/route_planner.hpp"
#include "linenav/pipeline/map/sim_loop/closed_loop.hpp"

namespace linenav::sim_loop {
namespace {

namespace fs = std::filesystem;

constexpr double kEndTolerance = 0.10;  // m (issue 19 point 5)
constexpr double kMaxRms = 0.03;        // m
// Teach at the daemon's recording rate (recorder.record_hz: 10); repeat at 20 fps, the
// simulated repeats' default (sim_loop::RepeatOptions) and below the daemon's camera rate
// (camera.fps: 30; the match stage takes the freshest frame). At 10 fps the turn into the
// branch lags by key images: RMS 11.2 cm, max 25 cm through the junction (measured).
constexpr double kFps = 10.0;
constexpr double kRepeatFps = 20.0;
constexpr double kBefore = 2.0;       // m, A before the junction
constexpr double kBranchStart = 1.0;  // m, J before the junction
constexpr double kAfter = 1.8;        // m, B past the junction

struct Tee {
  sim::WorldDesc world;
  Eigen::Vector2d A, J, X, B, C;  // X: the junction's centre on the path
};

// The world: gen:TEE_SEED:short, the first short world (seeds 1, 2, ...) with a side branch
// whose route the generator kept (checked here: a generator change that loses it must pick
// again by the same rule).
Tee tee() {
  Tee t;
  t.world = sim::generateWorld({TEE_SEED, true});
  const sim::RouteDesc* branch = nullptr;
  for (const sim::RouteDesc& r : t.world.routes) {
    if (r.name.rfind("branch", 0) == 0) {
      branch = &r;
      break;
    }
  }
  if (branch == nullptr)
    throw std::runtime_error("gen:" + std::to_string(TEE_SEED) + ":short has no side branch route");
  t.X = branch->waypoints[1];
  const Eigen::Vector2d d = (branch->waypoints[1] - branch->waypoints[0]).normalized();
  t.A = t.X - kBefore * d;
  t.J = t.X - kBranchStart * d;
  t.B = t.X + kAfter * d;
  t.C = branch->waypoints[2];
  return t;
}

sim::WorldDesc along(const Tee& t, const std::string& name, std::vector<Eigen::Vector2d> waypoints) {
  sim::WorldDesc w = t.world;
  w.routes.push_back({name, std::move(waypoints)});
  return sim::withRoute(w, name);
}

TeachOptions teachOptions(const std::string& source) {
  TeachOptions o;
  o.fps = kFps;
  o.builder.keep_images = false;
  o.builder.source = source;
  o.footprint = sim::Footprint{};
  return o;
}

struct Figures {
  std::string what;
  int key_images = 0;
  double path_m = 0.0;
  bool completed = false;
  std::string collision;
  double end_error_m = 0.0;
  bool converged = false;
  double rms_m = 0.0;
  double max_m = 0.0;
  double mean_m = 0.0;
  int lost = 0;
  std::string end_state;
  double cpu_s = 0.0;
};

Figures measure(const std::string& what, const sim::WorldDesc& world, const map::Map& view,
                const std::vector<core::Pose2>& taught) {
  const std::clock_t cpu0 = std::clock();
  Figures f;
  f.what = what;
  f.key_images = static_cast<int>(view.size());
  const sim::Path reference = referencePath(taught);
  f.path_m = reference.length();
  RepeatOptions r;
  r.start = taught.front();
  r.fps = kRepeatFps;
  r.footprint = sim::Footprint{};
  r.max_time_s = 3.0 * f.path_m / 0.05;
  const RepeatResult rr = repeat(world, sim::defaultIntrinsics(), sim::CameraMount{}, view, reference, r);
  f.completed = rr.completed;
  f.collision = rr.collision ? rr.collision->what : "";
  f.lost = rr.lost_events;
  f.end_state = rr.end_state;
  const core::Pose2& end = taught.back();
  const core::Pose2& stop = rr.trajectory.back();
  const double gap = std::hypot(stop.x - end.x, stop.y - end.y);
  const double ahead = reference.project({stop.x, stop.y}).along - reference.project({end.x, end.y}).along;
  f.end_error_m = ahead < 0.0 ? -gap : gap;
  double sum_sq = 0.0, sum = 0.0;
  int n = 0;
  for (const double l : rr.lateral) {
    const double lat = std::abs(l);
    if (!f.converged && lat < 0.05) f.converged = true;
    if (!f.converged) continue;
    sum_sq += lat * lat;
    sum += lat;
    f.max_m = std::max(f.max_m, lat);
    ++n;
  }
  if (n > 0) {
    f.rms_m = std::sqrt(sum_sq / n);
    f.mean_m = sum / n;
  }
  f.cpu_s = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
  return f;
}

void expectBounds(const Figures& f) {
  EXPECT_TRUE(f.completed) << f.what << ": end state " << f.end_state;
  EXPECT_TRUE(f.collision.empty()) << f.what << ": touched " << f.collision;
  EXPECT_LE(std::abs(f.end_error_m), kEndTolerance) << f.what;
  EXPECT_TRUE(f.converged) << f.what;
  EXPECT_LE(f.rms_m, kMaxRms) << f.what;
}

std::string header(const std::string& address) {
  char head[320];
  std::snprintf(head, sizeof head,
                "%-34s %5s %6s %4s %8s %-9s %6s %6s %6s %4s %6s\n%-34s %5s %6s %4s %8s %-9s %6s %6s %6s %4s %6s\n",
                ("repeat (" + address + ")").c_str(), "keys", "path", "done", "end err", "collision", "mean", "RMS",
                "max", "lost", "cpu", "", "", "m", "", "m", "", "cm", "cm", "cm", "", "s");
  return head;
}

std::string row(const Figures& f) {
  char buf[320];
  std::snprintf(buf, sizeof buf, "%-34s %5d %6.2f %4s %+8.3f %-9s %6.1f %6.1f %6.1f %4d %6.1f\n", f.what.c_str(),
                f.key_images, f.path_m, f.completed ? "yes" : "no", f.end_error_m,
                f.collision.empty() ? "none" : f.collision.substr(0, 9).c_str(), 100.0 * f.mean_m, 100.0 * f.rms_m,
                100.0 * f.max_m, f.lost, f.cpu_s);
  return buf;
}

struct Outcome {
  bool ran = false;  // the scenario got as far as the repeats
  Tee tee;
  Figures ab;                     // A-B along its planned route in the graph
  Figures ac;                     // A-C planned through the junction
  std::optional<Figures> single;  // A-C taught in one go
};

// Teach, merge and the three repeats, once for both tests; fatal failures end it early.
void scenario(Outcome& out) {
  const Tee t = tee();
  const core::Intrinsics K = sim::defaultIntrinsics();
  const sim::CameraMount mount;
  const std::string address = sim::genAddress({TEE_SEED, true});
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // the figures as they come, also into a ctest log
  std::printf("%s: junction at (%.2f, %.2f), A (%.2f, %.2f), J (%.2f, %.2f), B (%.2f, %.2f), C (%.2f, %.2f)\n",
              address.c_str(), t.X.x(), t.X.y(), t.A.x(), t.A.y(), t.J.x(), t.J.y(), t.B.x(), t.B.y(), t.C.x(),
              t.C.y());

  // Teach A-B.
  const sim::WorldDesc ab_world = along(t, "A-B", {t.A, t.B});
  const TeachResult ab = teach(ab_world, K, mount, teachOptions(address + " A-B"));
  ASSERT_TRUE(ab.completed && !ab.collision) << "teach A-B";

  // Teach J-C from a place of that map: localized there first.
  const sim::WorldDesc jc_world = along(t, "B-C", {t.J, t.X, t.C});
  map::RouteStart start;
  {
    const sim::Scene scene = sim::buildScene(jc_world);
    sim::Renderer renderer(scene, K, mount);
    cv::Mat gray;
    renderer.render(scene.path.start(), gray);
    features::Extractor extractor(K);
    features::Features f;
    extractor.extract(gray, f);
    map::Localizer localizer(ab.map);
    const map::InitialResult r = localizer.initial(f);
    ASSERT_TRUE(r.ok) << "the branch's start is not localized in the A-B map";
    start = {"A-B", r.best, r.best_matches};
    std::printf("branch teach localized at key image %d of A-B (%d matches; I_P %d, I_N %d)\n", r.best, r.best_matches,
                r.placement.I_P, r.placement.I_N);
  }
  TeachResult jc = teach(jc_world, K, mount, teachOptions(address + " B-C"));
  ASSERT_TRUE(jc.completed && !jc.collision) << "teach B-C";
  jc.map.setStart(start);

  // Merge, then through the store as `linenav map merge` and the daemon do.
  map::MergeOptions mo;
  mo.name = "B-C";
  mo.base_name = "A-B";
  const map::MergeResult merged = map::mergeRoute(ab.map, jc.map, mo);
  std::printf("merge: start: %s\n       end: %s\n%s", map::describe(merged.start).c_str(),
              map::describe(merged.end).c_str(), map::describeGraph(merged.map).c_str());
  ASSERT_TRUE(merged.start.joined);
  EXPECT_FALSE(merged.end.joined) << "the branch ends in a dead end the A-B map never saw";
  const fs::path dir = fs::temp_directory_path() / ("linenav_branching_" + std::to_string(::getpid()));
  map::saveMap(merged.map, dir);
  const map::Map graph = map::loadMap(dir);
  fs::remove_all(dir);
  EXPECT_EQ(map::routeNames(graph), (std::vector<std::string>{"A-B", "B-C"}));

  map::RouteRequest to_b;
  to_b.route = "A-B";
  map::RouteRequest to_c;
  to_c.route = "B-C";
  const map::RouteView view_b = map::routeView(graph, to_b);
  const map::RouteView view_c = map::routeView(graph, to_c);
  std::printf("plan A-B: %s\nplan A-C: %s\n", map::describe(view_b.plan).c_str(), map::describe(view_c.plan).c_str());
  EXPECT_EQ(view_b.plan.joins, 0);
  EXPECT_EQ(view_c.plan.joins, 1);
  map::RouteRequest to_node;
  to_node.to = view_c.nodes.back();
  EXPECT_EQ(map::planRoute(graph, to_node).nodes, view_c.nodes) << "--to the branch's end plans the same";

  // The taught A-C trajectory of the graph: A-B's up to where the branch teach started, then
  // the branch's.
  std::vector<core::Pose2> taught_ac;
  const Eigen::Vector2d d = (t.B - t.A).normalized();
  for (const core::Pose2& p : ab.trajectory) {
    if ((Eigen::Vector2d(p.x, p.y) - t.J).dot(d) < 0.0) taught_ac.push_back(p);
  }
  taught_ac.insert(taught_ac.end(), jc.trajectory.begin(), jc.trajectory.end());

  out.ran = true;
  out.tee = t;
  out.ab = measure("A-B, planned in the graph", t.world, view_b.map, ab.trajectory);
  out.ac = measure("A-C, planned through the junction", t.world, view_c.map, taught_ac);
  std::printf("%s%s%s", header(address).c_str(), row(out.ab).c_str(), row(out.ac).c_str());
  std::printf("teach: A-B %.1f s, B-C %.1f s (wall)\n", ab.seconds, jc.seconds);
}

// A-C taught in one go and repeated, for comparison (the targets test only: it adds a teach
// and a repeat).
void single(Outcome& out) {
  const Tee& t = out.tee;
  const std::string address = sim::genAddress({TEE_SEED, true});
  const sim::WorldDesc ac_world = along(t, "A-C", {t.A, t.X, t.C});
  const TeachResult ac = teach(ac_world, sim::defaultIntrinsics(), sim::CameraMount{}, teachOptions(address + " A-C"));
  ASSERT_TRUE(ac.completed && !ac.collision) << "teach A-C";
  out.single = measure("A-C, taught in one go", t.world, ac.map, ac.trajectory);
  std::printf("%s%s%s%s", header(address).c_str(), row(out.ab).c_str(), row(out.ac).c_str(), row(*out.single).c_str());
  std::printf("teach: A-C %.1f s (wall)\n", ac.seconds);
}

Outcome& outcome() {
  static Outcome o;
  static bool done = false;
  if (!done) {
    done = true;
    scenario(o);
  }
  return o;
}

// In make test: the join is found (asserted in the scenario), and both planned repeats meet
// issue 19 point 5's bounds.
TEST(BranchingRoutes, BothRoutesMeetTheBoundsThroughTheJunction) {
  const Outcome& o = outcome();
  ASSERT_TRUE(o.ran);
  expectBounds(o.ab);
  expectBounds(o.ac);
}

// The comparison (label targets): A-C taught in one go and repeated the same way, the three
// repeats' figures side by side. It fails only when the measuring itself fails (a teach that
// does not reach its end); the single-route repeat's own figures are reported, not bounded.
TEST(BranchingRoutes, ComparesWithASingleRouteTaughtInOneGo) {
  Outcome& o = outcome();
  ASSERT_TRUE(o.ran);
  single(o);
  ASSERT_TRUE(o.single);
  RecordProperty("single_completed", o.single->completed ? 1 : 0);
}

}  // namespace
}  // namespace linenav::sim_loop
