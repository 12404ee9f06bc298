// SPDX-License-Identifier: MIT
// Initial localization (Sec. II-D.1) on rendered views: a map taught in the simulated room,
// then 20 random start poses along the taught path; the chosen (I_P, I_N) must bracket the
// true position. Successive localization must advance through the key images in order.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "linenav/pipeline/map/localizer.hpp"
#include "linenav/pipeline/map/sim_loop/closed_loop.hpp"

namespace linenav::map {
namespace {

struct Taught {
  sim::WorldDesc world;
  sim::Scene scene;
  core::Intrinsics K;
  sim::CameraMount mount;
  sim_loop::TeachResult teach;
  sim::Path reference;
  std::vector<double> key_along;  // arc length of each key image's pose on the reference
};

const Taught& room() {
  static const Taught t = [] {
    Taught r;
    r.world = sim::loadWorld(sim::findWorld("room"));
    r.scene = sim::buildScene(r.world);
    r.K = sim::defaultIntrinsics();
    sim_loop::TeachOptions o;
    o.builder.keep_images = false;
    r.teach = sim_loop::teach(r.world, r.K, r.mount, o);
    r.reference = sim_loop::referencePath(r.teach.trajectory);
    for (const KeyImage& k : r.teach.map.keyImages()) {
      r.key_along.push_back(r.reference.project({k.pose->x, k.pose->y}).along);
    }
    return r;
  }();
  return t;
}

TEST(InitialLocalization, PicksTheSegmentOfTheStartPoseFrom19Of20RandomStarts) {
  const Taught& t = room();
  ASSERT_GE(t.teach.map.size(), 4U);
  sim::Renderer renderer(t.scene, t.K, t.mount);
  features::Extractor extractor(t.K);
  Localizer localizer(t.teach.map);
  std::mt19937 rng(2016);
  std::uniform_real_distribution<double> along(0.3, t.reference.length() - 0.3);
  std::uniform_real_distribution<double> lateral(-0.1, 0.1);
  std::uniform_real_distribution<double> heading(-0.05, 0.05);
  const double slack = 0.25;  // m: a start next to a key image may go to either side of it
  cv::Mat gray;
  features::Features f;
  int hits = 0;
  for (int i = 0; i < 20; ++i) {
    const double s = along(rng);
    const core::Pose2 pose = sim_loop::offsetStart(t.reference, s, lateral(rng), heading(rng));
    renderer.render(pose, gray);
    extractor.extract(gray, f);
    const InitialResult r = localizer.initial(f);
    const bool hit = r.ok && t.key_along[static_cast<std::size_t>(r.placement.I_P)] - slack <= s &&
                     s <= t.key_along[static_cast<std::size_t>(r.placement.I_N)] + slack;
    if (hit) ++hits;
    std::printf("start %2d at %5.2f m: I_P %2d (%5.2f m) I_N %2d (%5.2f m), %d matches %s\n", i, s, r.placement.I_P,
                r.ok ? t.key_along[static_cast<std::size_t>(r.placement.I_P)] : -1.0, r.placement.I_N,
                r.ok ? t.key_along[static_cast<std::size_t>(r.placement.I_N)] : -1.0, r.best_matches,
                hit ? "" : "MISS");
  }
  RecordProperty("hits_of_20", hits);
  EXPECT_GE(hits, 19);
}

TEST(SuccessiveLocalization, AdvancesThroughTheKeyImagesInOrderAlongTheTaughtFrames) {
  const Taught& t = room();
  sim::Renderer renderer(t.scene, t.K, t.mount);
  features::Extractor extractor(t.K);
  Localizer localizer(t.teach.map);
  localizer.place({0, 1, t.teach.map.next(1)});
  cv::Mat gray;
  features::Features f;
  int last_N = 1;
  bool ended = false;
  // Replaying the teach run at three times its frame rate (poses interpolated between teach
  // frames), as the repeat camera runs faster than the teach one: a switch takes two frames
  // and in the turns the key images lie a teach frame or two apart.
  const std::vector<core::Pose2>& path = t.teach.trajectory;
  for (std::size_t j = 0; j + 1 < 3 * path.size(); ++j) {
    const std::size_t i = j / 3;
    const double u = (j % 3) / 3.0;
    const core::Pose2& p0 = path[i];
    const core::Pose2& p1 = path[std::min(i + 1, path.size() - 1)];
    const core::Pose2 pose{p0.x + u * (p1.x - p0.x), p0.y + u * (p1.y - p0.y),
                           p0.theta + u * core::wrapAngle(p1.theta - p0.theta)};
    renderer.render(pose, gray);
    extractor.extract(gray, f);
    const SuccessiveResult r = localizer.successive(f);
    ASSERT_NE(r.decision, SwitchDecision::lost)
        << "view " << j << " of " << 3 * path.size() << ", I_N " << localizer.placement().I_N << " of "
        << t.teach.map.size() << ", n(I_P, I_a) " << r.counts.n_P_a << ", n(I_a, I_N) " << r.counts.n_a_N;
    EXPECT_GE(localizer.placement().I_N, last_N);
    EXPECT_LE(localizer.placement().I_N, last_N + 1) << "skipped a key image at view " << j;
    last_N = localizer.placement().I_N;
    if (r.decision == SwitchDecision::end_of_map) {
      ended = true;
      break;
    }
  }
  EXPECT_TRUE(ended);
  EXPECT_EQ(last_N, static_cast<int>(t.teach.map.size()) - 1);
}

}  // namespace
}  // namespace linenav::map
