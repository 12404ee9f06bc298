// SPDX-License-Identifier: MIT
// The CTest fixture teach.<world> (see shared_teach.hpp): one teach of the built-in world
// LINENAV_WORLD, every frame mapped by the defaults' builder and by `profile: paper`'s, both
// written under $LINENAV_TEACH_DIR/<world>/ for the closed-loop and paper-mode tests of that
// world. It checks what those tests would otherwise check of their own teach (completed,
// untouched, key images along the path) and that each saved teach reads back identical.
#include <gtest/gtest.h>

#include <cstdio>

#include "shared_teach.hpp"

namespace linenav::sim_loop {
namespace {

const std::string kWorld = LINENAV_WORLD;

void expectSameTeach(const TeachResult& a, const TeachResult& b, const std::string& what) {
  ASSERT_EQ(a.frames, b.frames) << what;
  EXPECT_EQ(a.length_m, b.length_m) << what;
  EXPECT_EQ(a.completed, b.completed) << what;
  ASSERT_EQ(a.trajectory.size(), b.trajectory.size()) << what;
  for (std::size_t i = 0; i < a.trajectory.size(); ++i) {
    EXPECT_TRUE(a.trajectory[i].x == b.trajectory[i].x && a.trajectory[i].y == b.trajectory[i].y &&
                a.trajectory[i].theta == b.trajectory[i].theta)
        << what << ": pose " << i;
  }
  ASSERT_EQ(a.map.size(), b.map.size()) << what;
  EXPECT_EQ(a.map.edges(), b.map.edges()) << what;
  for (std::size_t k = 0; k < a.map.size(); ++k) {
    const map::KeyImage& x = a.map.keyImages()[k];
    const map::KeyImage& y = b.map.keyImages()[k];
    EXPECT_EQ(x.frame, y.frame) << what << ": key image " << k;
    EXPECT_EQ(x.time_s, y.time_s) << what << ": key image " << k;
    EXPECT_EQ(x.arc_m, y.arc_m) << what << ": key image " << k;
    ASSERT_TRUE(x.pose && y.pose) << what << ": key image " << k;
    EXPECT_TRUE(x.pose->x == y.pose->x && x.pose->y == y.pose->y && x.pose->theta == y.pose->theta)
        << what << ": key image " << k;
    ASSERT_EQ(x.features.size(), y.features.size()) << what << ": key image " << k;
    for (std::size_t s = 0; s < x.features.size(); ++s) {
      const features::Segment& p = x.features.segments[s];
      const features::Segment& q = y.features.segments[s];
      EXPECT_TRUE(p.a == q.a && p.b == q.b && p.rho == q.rho && p.theta == q.theta && p.an == q.an && p.bn == q.bn)
          << what << ": key image " << k << " segment " << s;
    }
    EXPECT_EQ(cv::norm(x.features.descriptors, y.features.descriptors, cv::NORM_L1), 0.0)
        << what << ": key image " << k;
  }
}

TEST(TeachFixture, TeachesOnceAndWritesTheDefaultAndPaperMaps) {
  const auto default_dir = testing::sharedTeachDir(kWorld, "default");
  const auto paper_dir = testing::sharedTeachDir(kWorld, "paper");
  ASSERT_TRUE(default_dir && paper_dir) << "LINENAV_TEACH_DIR is not set (ctest sets it for this fixture)";
  const sim::WorldDesc world = sim::loadWorld(sim::findWorld(kWorld));
  const core::Intrinsics K = sim::defaultIntrinsics();
  const sim::CameraMount mount;
  TeachOptions o;
  o.builder = testing::teachBuilder("default");
  map::MapBuilder paper_builder(K, testing::teachBuilder("paper"));
  o.on_frame = [&paper_builder](const sim::PoseSample& s, const cv::Mat& gray) {
    (void)paper_builder.addFrame(gray, s.time_s, s.pose);
  };
  const TeachResult taught = teach(world, K, mount, o);
  TeachResult paper = taught;
  paper.map = paper_builder.finish();
  std::printf("[%s] shared teach: %d frames over %.1f m -> %zu key images (default), %zu (paper) in %.1f s\n",
              kWorld.c_str(), taught.frames, taught.length_m, taught.map.size(), paper.map.size(), taught.seconds);
  EXPECT_TRUE(taught.completed);
  EXPECT_FALSE(taught.collision.has_value()) << "touched " << (taught.collision ? taught.collision->what : "");
  EXPECT_GE(taught.map.size(), 5U);
  EXPECT_GE(paper.map.size(), 5U);
  testing::saveTeach(taught, *default_dir);
  testing::saveTeach(paper, *paper_dir);
  expectSameTeach(taught, testing::loadTeach(*default_dir), "default");
  expectSameTeach(paper, testing::loadTeach(*paper_dir), "paper");
}

}  // namespace
}  // namespace linenav::sim_loop
