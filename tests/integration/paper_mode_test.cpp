// SPDX-License-Identifier: MIT
// The paper's method end to end (issue 19, point 8): `profile: paper` (core/profile.hpp), every
// departure of the defaults set back to the paper's value, for the teach's map and for the
// repeat, in one built-in world per binary (LINENAV_WORLD), from the offset start of the
// closed-loop tests (0.25 m left, 8 deg, 2 m along). The figures are printed beside the bounds;
// what the paper's method achieves in each world is asserted as measured (see the README's
// departures section and tests/integration/CMakeLists.txt), so a change that makes it worse
// fails here as any regression does.
#include <gtest/gtest.h>

#include <cstdio>
#include <numbers>

#include "linenav/core/profile.hpp"
#include "linenav/pipeline/map/sim_loop/closed_loop.hpp"
#include "shared_teach.hpp"

namespace linenav::sim_loop {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
const std::string kWorld = LINENAV_WORLD;

struct PaperRun {
  TeachResult teach;
  RepeatResult repeat;
};

const PaperRun& paperRun() {
  static const PaperRun r = [] {
    PaperRun out;
    const core::DaemonConfig paper = core::profileBase("paper");
    const sim::WorldDesc world = sim::loadWorld(sim::findWorld(kWorld));
    const core::Intrinsics K = sim::defaultIntrinsics();
    const sim::CameraMount mount;
    std::string source;
    out.teach = testing::sharedTeach(kWorld, world, K, mount, "paper", &source);
    const sim::Path reference = referencePath(out.teach.trajectory);
    RepeatOptions o;
    o.start = offsetStart(reference, 2.0, 0.25, 8.0 * kDeg);
    o.navigator = NavigatorOptions::fromConfig(paper);
    out.repeat = repeat(world, K, mount, out.teach.map, reference, o);
    const RepeatResult& p = out.repeat;
    std::printf("[%s] paper: teach %d frames over %.1f m -> %zu key images (%s)\n", kWorld.c_str(), out.teach.frames,
                out.teach.length_m, out.teach.map.size(), source.c_str());
    std::printf(
        "[%s] paper: offset start frames %d completed %d collision %s converge %s m | after 3 m: mean %.3f rms %.3f "
        "max %.3f m | stopped %.2f m before the end (state %s) | drove %.1f m | lost %d | switches %d\n",
        kWorld.c_str(), p.frames, p.completed, p.collision ? p.collision->what.c_str() : "none",
        p.converge_m ? std::to_string(*p.converge_m).c_str() : "never", p.lateral_mean_m, p.lateral_rms_m,
        p.lateral_max_m, p.remaining_m, p.end_state.c_str(), p.distance_m, p.lost_events, p.switches);
    return out;
  }();
  return r;
}

TEST(PaperMode, TeachWithThePapersKeyImageRuleCompletesAndMapsThePath) {
  const PaperRun& r = paperRun();
  EXPECT_TRUE(r.teach.completed);
  EXPECT_FALSE(r.teach.collision.has_value());
  EXPECT_GE(r.teach.map.size(), 5U);
  ::testing::Test::RecordProperty("key_images", static_cast<int>(r.teach.map.size()));
}

TEST(PaperMode, RepeatFromTheOffsetStart) {
  const RepeatResult& r = paperRun().repeat;
  ::testing::Test::RecordProperty("completed", r.completed ? 1 : 0);
  ::testing::Test::RecordProperty("max_m", std::to_string(r.lateral_max_m));
  ::testing::Test::RecordProperty("rms_m", std::to_string(r.lateral_rms_m));
  ::testing::Test::RecordProperty("remaining_m", std::to_string(r.remaining_m));
  EXPECT_FALSE(r.collision.has_value()) << "touched " << (r.collision ? r.collision->what : "");
  EXPECT_TRUE(r.completed) << "the paper's method stopped " << r.remaining_m << " m before the end (state "
                           << r.end_state << ")";
  ASSERT_TRUE(r.converge_m.has_value()) << "lateral error never fell below 5 cm";
  // Measured with the paper's method: room max 0.109 m (mean 0.049, rms 0.057 after 3 m,
  // converged after 3.5 m, stopped 0.07 m before the end in end_of_map); corridor max 0.220 m
  // (mean 0.092, rms 0.106, converged after 11.5 m, 2 losses recovered, stopped at the end in
  // end_of_map). The defaults do 0.065 m in the corridor. The bounds leave 2-3 cm.
  EXPECT_LE(r.lateral_max_m, kWorld == "room" ? 0.13 : 0.25);
}

}  // namespace
}  // namespace linenav::sim_loop
