// SPDX-License-Identifier: MIT
// Teach, map and repeat in generated worlds (issue 19, point 5): for each world a person-like
// teach (sim::PersonTeach, seeded by the world's seed) is rendered and mapped online, then the
// path is repeated from an offset start through linenav::Navigator, all with the closed-loop
// machinery of `linenav demo` (sim_loop::teach / repeat). Collision is the Pioneer's
// footprint touching a wall or an object, on ground truth.
//
// Tests:
// - Seeds/GeneratedWorld.RunsAndRecords/gen_N (N = 1..20, label "targets"): one world each,
//   its figures printed and written to LINENAV_RESULTS_DIR/gen_N.tsv. Fails only when the
//   measuring itself fails (the teach did not complete, an exception).
// - Table.TwentySeedsMeetTheTargets (label "targets", after the 20): prints the table
//   (also written to LINENAV_RESULTS_DIR/table.txt, which `make targets` shows) and checks
//   the targets: >= 19 of 20 complete; each completed run stops within 0.10 m of the taught
//   end, with lateral RMS <= 3 cm after convergence; no run collides.
// - Quick/QuickWorld.MeetsTheBounds/gen_N_short (label "integration", in make test): three
//   short worlds with those bounds each, chosen by their features (see kQuickSeeds).
// With LINENAV_GEN_TEACH=constant in the environment the teach drives the world's constant
// speeds instead of a person's (figures in LINENAV_RESULTS_DIR/constant/), to tell what the
// teacher's driving costs from what the world costs.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "linenav/drivers/sim/teach.hpp"
#include "linenav/drivers/sim/world_gen.hpp"
#include "linenav/pipeline/map/sim_loop/closed_loop.hpp"

namespace linenav::sim_loop {
namespace {

namespace fs = std::filesystem;

// The bounds of issue 19 point 5.
constexpr double kEndTolerance = 0.10;  // m, stop vs the taught end
constexpr double kMaxRms = 0.03;        // m, lateral RMS after convergence
constexpr int kSeeds = 20;
constexpr int kMinCompleted = 19;
// Both cameras at the daemon's teach rate (conf/linenavd.yaml recorder.record_hz: 10); the
// repeat at 10 fps is also what the perturbed closed-loop repeats use.
constexpr double kFps = 10.0;

struct Figures {
  std::string world;
  std::string features;
  double path_m = 0.0;  // taught, along the reference
  int teach_frames = 0;
  int key_images = 0;
  bool completed = false;    // sim_loop's: stopped in end_of_map, near the end, touching nothing
  double end_error_m = 0.0;  // stop vs the taught end: distance, negative when short of it
  std::string collision;     // what the footprint touched, "" = nothing
  bool converged = false;
  double rms_m = 0.0;  // lateral, after the first frame within 5 cm
  double max_m = 0.0;
  double converge_m = 0.0;  // driven until then
  int lost = 0;
  std::string end_state;
  double start_lateral_m = 0.0;
  double start_heading_deg = 0.0;
  double teach_wall_s = 0.0;
  double repeat_wall_s = 0.0;
  double cpu_s = 0.0;         // CPU time of the whole world (generate, teach, map, repeat)
  double teach_cpu_s = -1.0;  // of the teach and mapping (-1: not recorded)
  double repeat_cpu_s = -1.0;

  [[nodiscard]] bool meetsBounds() const {
    return completed && collision.empty() && std::abs(end_error_m) <= kEndTolerance && converged && rms_m <= kMaxRms;
  }
};

bool constantTeach() {
  const char* mode = std::getenv("LINENAV_GEN_TEACH");
  return mode != nullptr && std::string(mode) == "constant";
}

// splitmix64 for the offset start: seeded, the same everywhere.
double draw(std::uint64_t& state, double lo, double hi) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return lo + (hi - lo) * static_cast<double>(z >> 11) * 0x1.0p-53;
}

std::string shortFeatures(const sim::WorldDesc& w) {
  std::string out;
  for (const std::string& t : sim::featureTokens(w)) {
    if (t.rfind("floor:", 0) == 0 || t.rfind("widths:", 0) == 0 || t.rfind("length:", 0) == 0) continue;
    out += (out.empty() ? "" : " ") + t;
  }
  return out;
}

Figures runWorld(const sim::GenOptions& g) {
  const std::clock_t cpu0 = std::clock();
  Figures f;
  const sim::WorldDesc world = sim::generateWorld(g);
  f.world = sim::genAddress(g);
  f.features = shortFeatures(world);
  const core::Intrinsics K = sim::defaultIntrinsics();
  const sim::CameraMount mount;

  TeachOptions t;
  t.fps = kFps;
  t.builder.keep_images = false;
  t.builder.source = f.world;
  if (!constantTeach()) {
    t.person = sim::PersonTeach{};
    t.person->seed = g.seed;
  }
  t.footprint = sim::Footprint{};
  const std::clock_t teach_cpu0 = std::clock();
  const TeachResult taught = teach(world, K, mount, t);
  f.teach_cpu_s = static_cast<double>(std::clock() - teach_cpu0) / CLOCKS_PER_SEC;
  f.teach_wall_s = taught.seconds;
  f.teach_frames = taught.frames;
  f.key_images = static_cast<int>(taught.map.size());
  if (!taught.completed || taught.collision) {
    ADD_FAILURE() << f.world << ": the teach run did not reach the end"
                  << (taught.collision ? " (touched " + taught.collision->what + ")" : "");
    return f;
  }
  const sim::Path reference = progressPath(taught.trajectory);
  f.path_m = reference.length();

  std::uint64_t state = g.seed * 1000003ull + (g.short_world ? 7 : 0);
  const double side = draw(state, 0.0, 1.0) < 0.5 ? -1.0 : 1.0;
  f.start_lateral_m = side * draw(state, 0.15, 0.3);
  f.start_heading_deg = (draw(state, 0.0, 1.0) < 0.5 ? -1.0 : 1.0) * draw(state, 4.0, 10.0);
  RepeatOptions r;
  r.start =
      offsetStart(reference, draw(state, 1.5, 2.5), f.start_lateral_m, f.start_heading_deg * std::numbers::pi / 180.0);
  r.fps = kFps;
  r.footprint = sim::Footprint{};
  if (const auto hit = sim::checkCollision(sim::buildScene(world), r.start, *r.footprint)) {
    ADD_FAILURE() << f.world << ": the offset start is inside " << hit->what;
    return f;
  }
  const auto rep0 = std::chrono::steady_clock::now();
  const std::clock_t repeat_cpu0 = std::clock();
  const RepeatResult rr = repeat(world, K, mount, taught.map, reference, r);
  f.repeat_cpu_s = static_cast<double>(std::clock() - repeat_cpu0) / CLOCKS_PER_SEC;
  f.repeat_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - rep0).count();
  f.completed = rr.completed;
  f.collision = rr.collision ? rr.collision->what : "";
  f.lost = rr.lost_events;
  f.end_state = rr.end_state;

  const core::Pose2& end = taught.trajectory.back();
  const core::Pose2& stop = rr.trajectory.back();
  const double gap = std::hypot(stop.x - end.x, stop.y - end.y);
  const double ahead = reference.project({stop.x, stop.y}).along - reference.project({end.x, end.y}).along;
  f.end_error_m = ahead < 0.0 ? -gap : gap;

  double driven = 0.0, sum_sq = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < rr.lateral.size(); ++i) {
    if (i > 0) {
      driven += std::hypot(rr.trajectory[i].x - rr.trajectory[i - 1].x, rr.trajectory[i].y - rr.trajectory[i - 1].y);
    }
    const double lat = std::abs(rr.lateral[i]);
    if (!f.converged && lat < 0.05) {
      f.converged = true;
      f.converge_m = driven;
    }
    if (!f.converged) continue;
    sum_sq += lat * lat;
    f.max_m = std::max(f.max_m, lat);
    ++n;
  }
  if (n > 0) f.rms_m = std::sqrt(sum_sq / n);
  f.cpu_s = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
  return f;
}

std::string header() {
  char buf[512];
  std::snprintf(
      buf, sizeof buf,
      "%-13s %6s %5s %4s %8s %-9s %6s %6s %6s %6s %6s  %s\n%-13s %6s %5s %4s %8s %-9s %6s %6s %6s %6s %6s  %s\n",
      "world", "path", "keys", "done", "end err", "collision", "RMS", "max", "teach", "repeat", "cpu", "features", "",
      "m", "", "", "m", "", "cm", "cm", "wall s", "wall s", "s", "(offset start: lateral m / heading deg)");
  return buf;
}

std::string row(const Figures& f) {
  char rms[16], mx[16];
  if (f.converged) {
    std::snprintf(rms, sizeof rms, "%.1f", 100.0 * f.rms_m);
    std::snprintf(mx, sizeof mx, "%.1f", 100.0 * f.max_m);
  } else {
    std::snprintf(rms, sizeof rms, "never");
    std::snprintf(mx, sizeof mx, "-");
  }
  char buf[768];
  std::snprintf(buf, sizeof buf, "%-13s %6.1f %5d %4s %+8.3f %-9s %6s %6s %6.0f %6.0f %6.0f  %s (%+.2f/%+.0f)%s%s\n",
                f.world.c_str(), f.path_m, f.key_images, f.completed ? "yes" : "no", f.end_error_m,
                f.collision.empty() ? "none" : f.collision.substr(0, 9).c_str(), rms, mx, f.teach_wall_s,
                f.repeat_wall_s, f.cpu_s, f.features.c_str(), f.start_lateral_m, f.start_heading_deg,
                f.completed ? "" : " end state ", f.completed ? "" : f.end_state.c_str());
  return buf;
}

const fs::path kResults = constantTeach() ? fs::path(LINENAV_RESULTS_DIR) / "constant" : fs::path(LINENAV_RESULTS_DIR);

fs::path resultFile(const std::string& world) {
  std::string name = world;
  for (char& c : name) c = c == ':' ? '_' : c;
  return kResults / (name + ".tsv");
}

void save(const Figures& f) {
  fs::create_directories(kResults);
  const fs::path path = resultFile(f.world);
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << f.world << '\t' << f.features << '\t' << f.path_m << '\t' << f.teach_frames << '\t' << f.key_images << '\t'
        << f.completed << '\t' << f.end_error_m << '\t' << (f.collision.empty() ? "-" : f.collision) << '\t'
        << f.converged << '\t' << f.rms_m << '\t' << f.max_m << '\t' << f.converge_m << '\t' << f.lost << '\t'
        << f.end_state << '\t' << f.start_lateral_m << '\t' << f.start_heading_deg << '\t' << f.teach_wall_s << '\t'
        << f.repeat_wall_s << '\t' << f.cpu_s << '\t' << f.teach_cpu_s << '\t' << f.repeat_cpu_s << '\n';
  }
  fs::rename(tmp, path);
}

std::optional<Figures> load(const std::string& world) {
  std::ifstream in(resultFile(world));
  std::string line;
  if (!in || !std::getline(in, line)) return std::nullopt;
  std::vector<std::string> v;
  std::stringstream ss(line);
  std::string item;
  while (std::getline(ss, item, '\t')) v.push_back(item);
  if (v.size() != 19 && v.size() != 21) return std::nullopt;  // (19: written before the CPU split)
  Figures f;
  f.world = v[0];
  f.features = v[1];
  f.path_m = std::stod(v[2]);
  f.teach_frames = std::stoi(v[3]);
  f.key_images = std::stoi(v[4]);
  f.completed = v[5] == "1";
  f.end_error_m = std::stod(v[6]);
  f.collision = v[7] == "-" ? "" : v[7];
  f.converged = v[8] == "1";
  f.rms_m = std::stod(v[9]);
  f.max_m = std::stod(v[10]);
  f.converge_m = std::stod(v[11]);
  f.lost = std::stoi(v[12]);
  f.end_state = v[13];
  f.start_lateral_m = std::stod(v[14]);
  f.start_heading_deg = std::stod(v[15]);
  f.teach_wall_s = std::stod(v[16]);
  f.repeat_wall_s = std::stod(v[17]);
  f.cpu_s = std::stod(v[18]);
  if (v.size() == 21) {
    f.teach_cpu_s = std::stod(v[19]);
    f.repeat_cpu_s = std::stod(v[20]);
  }
  return f;
}

Figures runAndRecord(const sim::GenOptions& g) {
  std::error_code ignored;
  fs::remove(resultFile(sim::genAddress(g)), ignored);  // no stale figures if this run dies
  const Figures f = runWorld(g);
  std::printf("%s%s  CPU: teach+map %.1f s, repeat %.1f s\n", header().c_str(), row(f).c_str(), f.teach_cpu_s,
              f.repeat_cpu_s);
  std::fflush(stdout);
  save(f);
  return f;
}

// The reference of a person-like teach runs forward once through its back-and-forth
// (progressPath), so deviations and the end are measured against where the teach went, not
// against its jiggles. Kinematics only, no rendering: cheap enough for make test.
TEST(ProgressPath, RunsForwardOnceThroughAPersonLikeTeach) {
  const sim::Scene scene = sim::buildScene(sim::generateWorld({4, false}));
  sim::TeachOptions o;
  o.person = sim::PersonTeach{};
  o.person->seed = 4;
  std::vector<core::Pose2> poses;
  const sim::TeachResult r = sim::runTeach(scene, o, [&](const sim::TeachFrame& f) {
    poses.push_back(f.sample.pose);
    return true;
  });
  ASSERT_TRUE(r.completed);
  ASSERT_GE(r.reversals, 6) << "the teach went back and forth";
  const sim::Path forward = progressPath(poses);
  const std::vector<Eigen::Vector2d>& w = forward.waypoints();
  int reversals = 0;
  for (std::size_t i = 2; i < w.size(); ++i) reversals += (w[i] - w[i - 1]).dot(w[i - 1] - w[i - 2]) < 0.0 ? 1 : 0;
  EXPECT_EQ(reversals, 0);
  // Pure pursuit cuts the corners a little; the centre line is the upper bound.
  EXPECT_LE(forward.length(), scene.path.length() + 0.05);
  EXPECT_GE(forward.length(), scene.path.length() - 0.6);
  double farthest = 0.0;
  for (const core::Pose2& p : poses) farthest = std::max(farthest, scene.path.project({p.x, p.y}).along);
  EXPECT_NEAR(scene.path.project(w.back()).along, farthest, 0.06) << "ends where the teach got farthest";
}

class GeneratedWorld : public ::testing::TestWithParam<int> {};

TEST_P(GeneratedWorld, RunsAndRecords) {
  (void)runAndRecord({static_cast<std::uint64_t>(GetParam()), false});
}
INSTANTIATE_TEST_SUITE_P(Seeds, GeneratedWorld, ::testing::Range(1, kSeeds + 1),
                         [](const ::testing::TestParamInfo<int>& i) { return "gen_" + std::to_string(i.param); });

TEST(Table, TwentySeedsMeetTheTargets) {
  std::vector<Figures> all;
  std::string table =
      std::string(constantTeach() ? "teach: the world's constant speeds (LINENAV_GEN_TEACH=constant)"
                                  : "teach: person-like (sim::PersonTeach, seeded by the world's seed)") +
      "; teach and repeat at 10 fps; offset start 0.15-0.3 m, 4-10 deg, 1.5-2.5 m along\n" + header();
  for (int seed = 1; seed <= kSeeds; ++seed) {
    const std::string world = "gen:" + std::to_string(seed);
    const std::optional<Figures> f = load(world);
    if (!f) {
      ADD_FAILURE() << world << ": no figures in " << resultFile(world) << " (run targets.generated.gen_" << seed
                    << " first)";
      continue;
    }
    table += row(*f);
    all.push_back(*f);
  }
  int completed = 0, within = 0, collided = 0, rms_ok = 0;
  double teach = 0.0, rep = 0.0, cpu = 0.0, teach_cpu = 0.0, repeat_cpu = 0.0;
  bool split = true;
  for (const Figures& f : all) {
    completed += f.completed ? 1 : 0;
    within += f.completed && std::abs(f.end_error_m) <= kEndTolerance ? 1 : 0;
    collided += f.collision.empty() ? 0 : 1;
    rms_ok += f.completed && f.converged && f.rms_m <= kMaxRms ? 1 : 0;
    teach += f.teach_wall_s;
    rep += f.repeat_wall_s;
    cpu += f.cpu_s;
    split = split && f.teach_cpu_s >= 0.0;
    teach_cpu += f.teach_cpu_s;
    repeat_cpu += f.repeat_cpu_s;
  }
  char summary[512];
  std::snprintf(
      summary, sizeof summary,
      "completed %d/%zu (target >= %d); of those: stopped within %.2f m of the taught end %d, lateral RMS "
      "<= %.0f cm after convergence %d; collisions %d (target 0)\nwall time: teach+map %.0f s, repeat %.0f s; "
      "CPU %.0f s\n",
      completed, all.size(), kMinCompleted, kEndTolerance, within, 100 * kMaxRms, rms_ok, collided, teach, rep, cpu);
  table += summary;
  if (split) {
    std::snprintf(summary, sizeof summary, "CPU: teach+map %.0f s, repeat %.0f s\n", teach_cpu, repeat_cpu);
    table += summary;
  }
  std::printf("%s", table.c_str());
  fs::create_directories(kResults);
  std::ofstream(kResults / "table.txt") << table;
  EXPECT_EQ(all.size(), static_cast<std::size_t>(kSeeds));
  EXPECT_GE(completed, kMinCompleted);
  EXPECT_EQ(within, completed) << "every completed run stops within " << kEndTolerance << " m of the taught end";
  EXPECT_EQ(rms_ok, completed) << "every completed run keeps lateral RMS <= " << kMaxRms << " m after convergence";
  EXPECT_EQ(collided, 0);
}

// Three short worlds for `make test`, picked by features before any of them was run: of
// gen:1:short, gen:2:short, ... the first with a U-turn; the first that passes a T-junction
// and has lockers at a turn; the first with a long bare stretch and a lighting change. The
// test checks the features are still there (a generator change that moves them must pick
// again by the same rule).
struct Quick {
  int seed;
  std::vector<std::string> needs;
};
const Quick kQuickSeeds[] = {
    {QUICK_SEED_U, {"u-turn"}},
    {QUICK_SEED_T, {"t-pass", "lockers@turn"}},
    {QUICK_SEED_BARE, {"bare"}},
};

class QuickWorld : public ::testing::TestWithParam<int> {};

TEST_P(QuickWorld, MeetsTheBounds) {
  const Quick& q = kQuickSeeds[GetParam()];
  const sim::GenOptions g{static_cast<std::uint64_t>(q.seed), true};
  const sim::WorldDesc world = sim::generateWorld(g);
  for (const std::string& need : q.needs) {
    ASSERT_TRUE(sim::hasFeature(world, need))
        << sim::genAddress(g) << " lost feature " << need << ": " << world.features;
  }
  if (GetParam() == 2) {
    ASSERT_TRUE(sim::hasFeature(world, "dim") || sim::hasFeature(world, "bright")) << world.features;
  }
  const Figures f = runAndRecord(g);
  EXPECT_TRUE(f.completed) << "end state " << f.end_state;
  EXPECT_TRUE(f.collision.empty()) << "touched " << f.collision;
  EXPECT_LE(std::abs(f.end_error_m), kEndTolerance);
  EXPECT_TRUE(f.converged);
  EXPECT_LE(f.rms_m, kMaxRms);
}
INSTANTIATE_TEST_SUITE_P(Quick, QuickWorld, ::testing::Range(0, 3), [](const ::testing::TestParamInfo<int>& i) {
  return "gen_" + std::to_string(kQuickSeeds[i.param].seed) + "_short";
});

}  // namespace
}  // namespace linenav::sim_loop
