// SPDX-License-Identifier: MIT
// The taught distance per key image (KeyImage::arc_m, issue 19 point 2): the map builder
// integrates it over every teach frame's pose, the store writes and reads it back, a map
// written before the field gets it from its key images' poses, and a damaged one is refused
// naming the field.
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <regex>
#include <string>

#include "linenav/core/durable_file.hpp"
#include "linenav/core/yaml_reader.hpp"
#include "linenav/pipeline/features/line_geometry.hpp"
#include "linenav/pipeline/map/map_builder.hpp"
#include "linenav/pipeline/map/map_store.hpp"

namespace linenav::map {
namespace {

namespace fs = std::filesystem;

core::Intrinsics intrinsics() {
  core::Intrinsics K;
  K.fx = K.fy = 500.0;
  K.cx = 319.5;
  K.cy = 239.5;
  return K;
}

Map arcMap(bool arcs, bool poses) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> x(0.0F, 639.0F);
  std::uniform_real_distribution<float> y(0.0F, 479.0F);
  const core::Intrinsics K = intrinsics();
  Map m(K, MapParams{});
  for (int i = 0; i < 4; ++i) {
    KeyImage k;
    k.frame = 5 * i;
    k.time_s = 1.0 * i;
    if (poses) k.pose = core::Pose2{0.5 * i, (i == 3 ? 0.4 : 0.0), 0.0};
    if (arcs) k.arc_m = 0.55 * i;
    k.features.kind = features::DescriptorKind::FastLbd;
    for (int s = 0; s < 10; ++s)
      k.features.segments.push_back(features::makeSegment({x(rng), y(rng)}, {x(rng), y(rng)}, K));
    k.features.descriptors = cv::Mat(10, 32, CV_8U, cv::Scalar(17 * i));
    m.appendKeyImage(std::move(k));
  }
  return m;
}

class MapArcTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("linenav_map_arc_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(MapArcTest, SavedDistancesLoadBack) {
  saveMap(arcMap(true, true), dir_ / "m");
  const Map l = loadMap(dir_ / "m");
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(l.key(i).arc_m.has_value());
    EXPECT_DOUBLE_EQ(*l.key(i).arc_m, 0.55 * i);
  }
}

TEST_F(MapArcTest, AMapWrittenWithoutThemGetsThemFromItsKeyImagesPoses) {
  saveMap(arcMap(false, true), dir_ / "m");
  const Map l = loadMap(dir_ / "m");
  ASSERT_TRUE(l.key(3).arc_m.has_value());
  EXPECT_DOUBLE_EQ(*l.key(0).arc_m, 0.0);
  EXPECT_DOUBLE_EQ(*l.key(2).arc_m, 1.0);
  EXPECT_NEAR(*l.key(3).arc_m, 1.0 + std::hypot(0.5, 0.4), 1e-12);
  // Without poses there is nothing to tell the distance by.
  saveMap(arcMap(false, false), dir_ / "n");
  EXPECT_FALSE(loadMap(dir_ / "n").key(3).arc_m.has_value());
}

TEST_F(MapArcTest, ADecreasingOrPartialDistanceIsRefusedNamingTheField) {
  saveMap(arcMap(true, true), dir_ / "m");
  const fs::path yaml = dir_ / "m" / "map.yaml";
  std::string text;
  {
    std::ifstream in(yaml);
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  text = text.substr(0, text.rfind("\nsections: {") + 1);  // without its seal
  // Each edit sealed again, as a crafted or hand-repaired file would be, so the checks
  // behind the seal are what refuses it.
  const auto loadError = [&](const std::string& edited) -> std::string {
    std::ofstream(yaml) << core::sealYaml(edited);
    try {
      (void)loadMap(dir_ / "m");
    } catch (const core::ConfigError& e) {
      return e.what();
    } catch (const MapError& e) {
      return e.what();
    }
    return "";
  };
  const std::string decreasing = std::regex_replace(text, std::regex("arc_m: 1\\.1\\d*"), "arc_m: 0.2");
  ASSERT_NE(decreasing, text);
  const std::string e1 = loadError(decreasing);
  EXPECT_NE(e1.find("arc_m"), std::string::npos) << e1;
  EXPECT_NE(e1.find("never decrease"), std::string::npos) << e1;
  const std::string partial = std::regex_replace(text, std::regex("\\n *arc_m: 0\\.55\\d*"), "");
  ASSERT_NE(partial, text);
  const std::string e2 = loadError(partial);
  EXPECT_NE(e2.find("arc_m"), std::string::npos) << e2;
}

// Poses along a half circle of radius 1 m, 60 frames: the builder's key images carry the
// distance along it (pi m at the end), not the chord between key images (2 m).
TEST(MapBuilderArc, TheDistanceIsIntegratedOverEveryFramesPose) {
  const core::Intrinsics K = intrinsics();
  MapBuilderOptions o;
  o.keep_images = false;
  MapBuilder b(K, o);
  cv::Mat img(K.height, K.width, CV_8UC1, cv::Scalar(90));
  for (int r = 0; r < 8; ++r) cv::rectangle(img, {40 + 70 * r, 60}, {80 + 70 * r, 400}, cv::Scalar(200), -1);
  const int n = 60;
  for (int i = 0; i < n; ++i) {
    const double a = std::numbers::pi * i / (n - 1);
    (void)b.addFrame(img, 0.1 * i, core::Pose2{std::sin(a), 1.0 - std::cos(a), a});
  }
  const Map m = b.finish();
  ASSERT_GE(m.size(), 2U);
  const KeyImage& last = m.keyImages().back();
  EXPECT_EQ(last.frame, n - 1);
  ASSERT_TRUE(last.arc_m.has_value());
  // The polygon through 60 points of the half circle: pi less a tiny chord error.
  EXPECT_NEAR(*last.arc_m, std::numbers::pi, 2e-3);
  EXPECT_DOUBLE_EQ(*m.keyImages().front().arc_m, 0.0);
  // A frame without a pose: the distance is unknown from there on.
  MapBuilder c(K, o);
  (void)c.addFrame(img, 0.0, core::Pose2{0, 0, 0});
  (void)c.addFrame(img, 0.1);
  (void)c.addFrame(img, 0.2, core::Pose2{0.2, 0, 0});
  const Map without = c.finish();
  for (const KeyImage& k : without.keyImages()) EXPECT_FALSE(k.arc_m.has_value()) << "key image " << k.id;
}

}  // namespace
}  // namespace linenav::map
