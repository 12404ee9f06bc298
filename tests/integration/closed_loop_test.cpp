// SPDX-License-Identifier: MIT
// Closed-loop teach and repeat in the simulated world (issue #5, "Done when"): one teach run
// per binary (the world is LINENAV_WORLD), shared by every test; each repeat renders the view
// at the simulated robot's ground-truth pose, feeds linenav::Navigator and drives the
// unicycle with its (v, omega). Deviations are measured against the taught trajectory.
#include "linenav/pipeline/map/sim_loop/closed_loop.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <numbers>
#include <random>

#include "linenav/pipeline/map/localizer.hpp"
#include "shared_teach.hpp"

namespace linenav::sim_loop {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
const std::string kWorld = LINENAV_WORLD;
// The bounds of the issue: max lateral deviation after convergence.
const double kMaxDeviation = kWorld == "room" ? 0.05 : 0.10;

struct Taught {
  sim::WorldDesc world;
  sim::Scene scene;
  core::Intrinsics K;
  sim::CameraMount mount;
  TeachResult teach;
  sim::Path reference;
  std::vector<double> key_along;  // arc length of each key image's pose on the reference

  // Initial localization put a start at arc length s between I_P and I_N, give or take slack.
  [[nodiscard]] bool inSegment(const map::InitialResult& r, double s, double slack) const {
    return r.ok && key_along[static_cast<std::size_t>(r.placement.I_P)] - slack <= s &&
           s <= key_along[static_cast<std::size_t>(r.placement.I_N)] + slack;
  }
};

const Taught& taught() {
  static const Taught t = [] {
    Taught r;
    r.world = sim::loadWorld(sim::findWorld(kWorld));
    r.scene = sim::buildScene(r.world);
    r.K = sim::defaultIntrinsics();
    std::string source;
    r.teach = testing::sharedTeach(kWorld, r.world, r.K, r.mount, "default", &source);
    r.reference = referencePath(r.teach.trajectory);
    for (const map::KeyImage& k : r.teach.map.keyImages()) {
      r.key_along.push_back(r.reference.project({k.pose->x, k.pose->y}).along);
    }
    std::printf("[%s] teach: %d frames over %.1f m -> %zu key images (%s)\n", kWorld.c_str(), r.teach.frames,
                r.teach.length_m, r.teach.map.size(), source.c_str());
    return r;
  }();
  return t;
}

RepeatResult run(const std::string& name, const RepeatOptions& o) {
  const Taught& t = taught();
  const RepeatResult r = repeat(t.world, t.K, t.mount, t.teach.map, t.reference, o);
  std::printf(
      "[%s] %-18s frames %4d completed %d collision %s converge %s m | after 3 m: mean %.3f rms %.3f max %.3f m | "
      "stopped %.2f m before the end | lost %d | %.1f Hz\n",
      kWorld.c_str(), name.c_str(), r.frames, r.completed, r.collision ? r.collision->what.c_str() : "none",
      r.converge_m ? std::to_string(*r.converge_m).c_str() : "never", r.lateral_mean_m, r.lateral_rms_m,
      r.lateral_max_m, r.remaining_m, r.lost_events, r.rate_hz);
  ::testing::Test::RecordProperty(name + "_max_m", std::to_string(r.lateral_max_m));
  ::testing::Test::RecordProperty(name + "_rms_m", std::to_string(r.lateral_rms_m));
  return r;
}

RepeatOptions offsetStart() {
  RepeatOptions o;
  o.start = sim_loop::offsetStart(taught().reference, 2.0, 0.25, 8.0 * kDeg);
  return o;
}

void expectCompletedWithoutTouching(const RepeatResult& r) {
  EXPECT_TRUE(r.stopped_at_end) << "the Navigator did not stop at the end of the map (state " << r.end_state << ")";
  EXPECT_FALSE(r.collision.has_value()) << "touched " << (r.collision ? r.collision->what : "");
  EXPECT_LT(r.remaining_m, 1.5) << "stopped too early";
}

TEST(ClosedLoop, TaughtMapHasKeyImagesAlongThePath) {
  const Taught& t = taught();
  EXPECT_FALSE(t.teach.collision.has_value());
  EXPECT_GE(t.teach.map.size(), 5U);
  if (kWorld == "corridor") {
    EXPECT_GE(t.teach.length_m, 32.0);
  }
}

// The repeat from the offset start (0.25 m left, 8 deg, 2 m along), run once per
// binary and shared by the two tests below.
const RepeatResult& offsetRepeat() {
  static const RepeatResult r = run("offset start", offsetStart());
  return r;
}

TEST(ClosedLoop, RepeatFromOffsetStartReachesTheEndWithoutTouching) {
  expectCompletedWithoutTouching(offsetRepeat());
}

TEST(ClosedLoop, RepeatFromOffsetStartConvergesWithin3mAndStaysClose) {
  const RepeatResult& r = offsetRepeat();
  expectCompletedWithoutTouching(r);
  ASSERT_TRUE(r.converge_m.has_value()) << "lateral error never fell below 5 cm";
  EXPECT_LE(*r.converge_m, 3.0);
  EXPECT_LE(r.lateral_max_m, kMaxDeviation);
}

TEST(ClosedLoop, InitialLocalizationPicksTheRightSegmentFrom19Of20Starts) {
  const Taught& t = taught();
  const std::vector<double>& key_along = t.key_along;
  sim::Renderer renderer(t.scene, t.K, t.mount);
  features::Extractor extractor(t.K);
  map::Localizer localizer(t.teach.map);
  std::mt19937 rng(32);
  std::uniform_real_distribution<double> along(0.3, t.reference.length() - 0.3);
  std::uniform_real_distribution<double> lateral(-0.1, 0.1);
  std::uniform_real_distribution<double> heading(-3.0 * kDeg, 3.0 * kDeg);
  cv::Mat gray;
  features::Features f;
  int hits = 0;
  for (int i = 0; i < 20; ++i) {
    const double s = along(rng);
    renderer.render(sim_loop::offsetStart(t.reference, s, lateral(rng), heading(rng)), gray);
    extractor.extract(gray, f);
    const map::InitialResult r = localizer.initial(f);
    const bool hit = t.inSegment(r, s, 0.25);
    hits += hit ? 1 : 0;
    if (!hit) {
      const auto at = [&](int k) { return k >= 0 ? key_along[static_cast<std::size_t>(k)] : -1.0; };
      std::printf("[%s] initial localization miss at %.2f m: I_P %d (%.2f m) I_N %d (%.2f m), %d matches\n",
                  kWorld.c_str(), s, r.placement.I_P, at(r.placement.I_P), r.placement.I_N, at(r.placement.I_N),
                  r.best_matches);
    }
  }
  std::printf("[%s] initial localization: %d of 20 starts in the right segment\n", kWorld.c_str(), hits);
  EXPECT_GE(hits, 19);
}

// The segment check of initial localization (map::LocalizerParams::segment_check) against
// the paper's rule (I_k's neighbour with the second-most two-view matches), on 40 starts
// within 0.6 m of a key image, where the side of I_k is the question.
TEST(ClosedLoop, InitialLocalizationSegmentCheckPicksTheSideAtLeastAsWellAsThePapersRule) {
  const Taught& t = taught();
  const std::vector<double>& key_along = t.key_along;
  sim::Renderer renderer(t.scene, t.K, t.mount);
  features::Extractor extractor(t.K);
  map::LocalizerParams paper;
  paper.segment_check = false;
  map::Localizer with_check(t.teach.map);
  map::Localizer papers_rule(t.teach.map, paper);
  std::mt19937 rng(61);
  std::uniform_int_distribution<int> key(1, static_cast<int>(key_along.size()) - 2);
  std::uniform_real_distribution<double> offset(-0.6, 0.6);
  const double slack = 0.1;
  cv::Mat gray;
  features::Features f;
  int hits_check = 0;
  int hits_paper = 0;
  int starts = 0;
  while (starts < 40) {
    const double s = key_along[static_cast<std::size_t>(key(rng))] + offset(rng);
    if (s < 0.3 || s > t.reference.length() - 0.3) continue;
    ++starts;
    renderer.render(sim_loop::offsetStart(t.reference, s, 0.0, 0.0), gray);
    extractor.extract(gray, f);
    hits_check += t.inSegment(with_check.initial(f), s, slack) ? 1 : 0;
    hits_paper += t.inSegment(papers_rule.initial(f), s, slack) ? 1 : 0;
  }
  std::printf("[%s] right segment of 40 starts near key images: segment check %d, paper's rule %d\n",
              kWorld.c_str(), hits_check, hits_paper);
  EXPECT_GE(hits_check, hits_paper);
  EXPECT_GE(hits_check, 36);
}

// The perturbed repeats (LINENAV_PERTURBED): in the room binary and in the corridor's, where
// the repeats of the 34 m corridor take ~85 s CPU each at 10 fps, so only motion blur runs in
// `make test` and the other four with `make targets` (tests/integration/CMakeLists.txt).
#if LINENAV_PERTURBED
// One test per perturbation so that `make targets` names the one that fails.
void perturbedRepeatCompletes(const std::string& name, const std::string& list) {
  RepeatOptions o;
  o.start = sim_loop::offsetStart(taught().reference, 0.5, 0.0, 0.0);
  o.perturb = sim::parsePerturbations(list, 7);
  o.fps = 10.0;  // affordable: five repeats in one binary
  const RepeatResult r = run(name, o);
  expectCompletedWithoutTouching(r);
}

TEST(ClosedLoop, PerturbedRepeatCompletesWithPeopleCrossing) { perturbedRepeatCompletes("people crossing", "people=3"); }
TEST(ClosedLoop, PerturbedRepeatCompletesWithLightingPlus30) { perturbedRepeatCompletes("lighting +30%", "exposure=1.3"); }
TEST(ClosedLoop, PerturbedRepeatCompletesWithLightingMinus30) {
  perturbedRepeatCompletes("lighting -30%", "exposure=0.7");
}
TEST(ClosedLoop, PerturbedRepeatCompletesWithMotionBlur) {
  perturbedRepeatCompletes("motion blur", "blur=0.04,noise=2");
}
// Furniture moved between teach and repeat: each world's movable boxes, by tens of cm.
TEST(ClosedLoop, PerturbedRepeatCompletesWithFurnitureMoved) {
  perturbedRepeatCompletes("furniture moved", kWorld == "room"
                                                  ? "move=table:0.3:0.2,move=box1:-0.3:0.2,move=cabinet2:0.4:0"
                                                  : "move=cabinet1:0.6:0,move=boxes1:-0.5:0,move=bin1:0:0.4");
}
#endif

}  // namespace
}  // namespace linenav::sim_loop
