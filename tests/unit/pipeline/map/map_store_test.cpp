// The map store: a saved map loads back identical, and load refuses damaged or foreign maps
// with an error that names the file and the field.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "linenav/core/yaml_reader.hpp"
#include "linenav/pipeline/features/line_geometry.hpp"
#include "linenav/pipeline/map/map_store.hpp"
#include "linenav/pipeline/map/navigator.hpp"

namespace linenav::map {
namespace {

namespace fs = std::filesystem;

core::Intrinsics testIntrinsics() {
  core::Intrinsics K;
  K.fx = 500.0;
  K.fy = 500.0;
  K.cx = 319.5;
  K.cy = 239.5;
  return K;
}

features::Features randomFeatures(std::mt19937& rng, const core::Intrinsics& K, int n) {
  std::uniform_real_distribution<float> x(0.0F, 639.0F);
  std::uniform_real_distribution<float> y(0.0F, 479.0F);
  std::uniform_int_distribution<int> byte(0, 255);
  features::Features f;
  f.kind = features::DescriptorKind::FastLbd;
  f.width = K.width;
  f.height = K.height;
  for (int i = 0; i < n; ++i) f.segments.push_back(features::makeSegment({x(rng), y(rng)}, {x(rng), y(rng)}, K));
  f.descriptors.create(n, 36, CV_8U);
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < 36; ++c) f.descriptors.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(byte(rng));
  }
  return f;
}

Map testMap(int keys, bool images) {
  std::mt19937 rng(7);
  const core::Intrinsics K = testIntrinsics();
  MapParams p;
  p.source = "unit test";
  p.min_three_view_matches = 21;
  p.min_inlier_ratio = 0.45;
  p.describe_smoothing_px = 2.5;
  Map m(K, p);
  for (int i = 0; i < keys; ++i) {
    KeyImage k;
    k.frame = 10 * i;
    k.time_s = 0.5 * i;
    if (i % 2 == 0) k.pose = core::Pose2{0.3 * i, -0.1 * i, 0.01 * i};
    k.features = randomFeatures(rng, K, 40 + i);
    if (images) {
      k.image = cv::Mat(K.height, K.width, CV_8UC1, cv::Scalar(0));
      cv::rectangle(k.image, {20 + 5 * i, 30}, {200, 300}, cv::Scalar(200), -1);
    }
    m.appendKeyImage(std::move(k));
  }
  return m;
}

class MapStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("linenav_map_store_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    map_dir_ = dir_ / "map";
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string yaml() const {
    std::ifstream in(map_dir_ / "map.yaml");
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  void writeYaml(const std::string& text) const { std::ofstream(map_dir_ / "map.yaml") << text; }

  // The message of the MapError or ConfigError that loading throws ("" if none).
  std::string loadError(const LoadOptions& o = {}) const {
    try {
      (void)loadMap(map_dir_, o);
    } catch (const MapError& e) {
      return e.what();
    } catch (const core::ConfigError& e) {
      return e.what();
    }
    return "";
  }

  fs::path dir_;
  fs::path map_dir_;
};

TEST_F(MapStoreTest, RoundTripKeepsKeyImagesGraphIntrinsicsAndParameters) {
  const Map m = testMap(5, true);
  saveMap(m, map_dir_);
  const Map l = loadMap(map_dir_);
  ASSERT_EQ(l.size(), 5U);
  EXPECT_EQ(l.edges(), m.edges());
  EXPECT_DOUBLE_EQ(l.intrinsics().cx, 319.5);
  EXPECT_EQ(l.params().min_three_view_matches, 21);
  EXPECT_DOUBLE_EQ(l.params().min_inlier_ratio, 0.45);
  EXPECT_EQ(l.params().source, "unit test");
  EXPECT_DOUBLE_EQ(l.params().describe_smoothing_px, 2.5);
  for (std::size_t i = 0; i < m.size(); ++i) {
    const KeyImage& a = m.keyImages()[i];
    const KeyImage& b = l.keyImages()[i];
    EXPECT_EQ(b.id, static_cast<int>(i));
    EXPECT_EQ(b.frame, a.frame);
    EXPECT_DOUBLE_EQ(b.time_s, a.time_s);
    ASSERT_EQ(b.pose.has_value(), a.pose.has_value());
    if (a.pose) {
      EXPECT_DOUBLE_EQ(b.pose->x, a.pose->x);
    }
    ASSERT_EQ(b.features.size(), a.features.size());
    for (std::size_t s = 0; s < a.features.size(); ++s) {
      EXPECT_EQ(b.features.segments[s].a, a.features.segments[s].a);
      EXPECT_EQ(b.features.segments[s].b, a.features.segments[s].b);
      EXPECT_DOUBLE_EQ(b.features.segments[s].rho, a.features.segments[s].rho);
      EXPECT_DOUBLE_EQ(b.features.segments[s].theta, a.features.segments[s].theta);
    }
    EXPECT_EQ(cv::norm(a.features.descriptors, b.features.descriptors, cv::NORM_L1), 0.0);
    ASSERT_FALSE(b.image.empty());
    EXPECT_EQ(cv::norm(a.image, b.image, cv::NORM_L1), 0.0);
  }
  EXPECT_EQ(l.next(1), 2);
  EXPECT_EQ(l.previous(1), 0);
  EXPECT_EQ(l.next(4), -1);
}

TEST_F(MapStoreTest, SaveReplacesAnExistingMapAndLeavesNoTemporaryDirectory) {
  saveMap(testMap(5, false), map_dir_);
  saveMap(testMap(3, false), map_dir_);
  EXPECT_EQ(loadMap(map_dir_).size(), 3U);
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir_)) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 1) << "temporary or old map directories left next to the map";
}

TEST_F(MapStoreTest, SaveRefusesToReplaceADirectoryThatIsNotAMap) {
  fs::create_directories(map_dir_);
  std::ofstream(map_dir_ / "notes.txt") << "precious";
  EXPECT_THROW(saveMap(testMap(2, false), map_dir_), MapError);
  EXPECT_TRUE(fs::exists(map_dir_ / "notes.txt"));
}

TEST_F(MapStoreTest, LoadRefusesATruncatedLinesFileNamingItAndTheField) {
  saveMap(testMap(3, false), map_dir_);
  const fs::path f = map_dir_ / "keys" / "000001.lines";
  fs::resize_file(f, fs::file_size(f) - 10);
  const std::string e = loadError();
  EXPECT_NE(e.find("000001.lines"), std::string::npos) << e;
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
  EXPECT_NE(e.find("key_images[1].lines"), std::string::npos) << e;
}

TEST_F(MapStoreTest, LoadRefusesAFlippedByteWithAChecksumError) {
  saveMap(testMap(3, false), map_dir_);
  const fs::path f = map_dir_ / "keys" / "000002.lines";
  std::fstream io(f, std::ios::in | std::ios::out | std::ios::binary);
  io.seekg(100);
  char c = 0;
  io.read(&c, 1);
  c = static_cast<char>(c ^ 0x10);
  io.seekp(100);
  io.write(&c, 1);
  io.close();
  const std::string e = loadError();
  EXPECT_NE(e.find("000002.lines"), std::string::npos) << e;
  EXPECT_NE(e.find("checksum mismatch"), std::string::npos) << e;
  EXPECT_NE(e.find("key_images[2].lines.fnv1a64"), std::string::npos) << e;
}

TEST_F(MapStoreTest, LoadRefusesACorruptedKeyImagePng) {
  saveMap(testMap(2, true), map_dir_);
  const fs::path f = map_dir_ / "keys" / "000000.png";
  std::fstream io(f, std::ios::in | std::ios::out | std::ios::binary);
  io.seekp(60);
  io.write("XY", 2);
  io.close();
  const std::string e = loadError();
  EXPECT_NE(e.find("000000.png"), std::string::npos) << e;
  EXPECT_NE(e.find("checksum mismatch"), std::string::npos) << e;
  // Without images the map itself is still usable.
  LoadOptions no_images;
  no_images.images = false;
  EXPECT_EQ(loadMap(map_dir_, no_images).size(), 2U);
}

TEST_F(MapStoreTest, LoadRefusesAnUnknownFormatVersion) {
  saveMap(testMap(2, false), map_dir_);
  std::string y = yaml();
  const auto at = y.find("version: 1");
  ASSERT_NE(at, std::string::npos);
  y.replace(at, 10, "version: 7");
  writeYaml(y);
  const std::string e = loadError();
  EXPECT_NE(e.find("map.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("version"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown map format version 7"), std::string::npos) << e;
}

// Maps written before descriptors could be smoothed have no describe_smoothing_px: they were
// described unsmoothed, and a repeat must describe its frames the same way.
TEST_F(MapStoreTest, AMapWithoutDescribeSmoothingLoadsAsUnsmoothed) {
  saveMap(testMap(2, false), map_dir_);
  std::string y = yaml();
  const auto at = y.find("describe_smoothing_px: 2.5\n");
  ASSERT_NE(at, std::string::npos) << y;
  y.erase(at, std::string("describe_smoothing_px: 2.5\n").size());
  // The key sits indented under parameters; drop the indentation the erase left behind.
  const auto line = y.rfind('\n', at);
  y.erase(line + 1, at - line - 1);
  writeYaml(y);
  EXPECT_DOUBLE_EQ(loadMap(map_dir_).params().describe_smoothing_px, 0.0);
}

TEST_F(MapStoreTest, LoadRefusesAnOutOfRangeDescribeSmoothingNamingTheKey) {
  saveMap(testMap(2, false), map_dir_);
  std::string y = yaml();
  const auto at = y.find("describe_smoothing_px: 2.5");
  ASSERT_NE(at, std::string::npos);
  y.replace(at, 26, "describe_smoothing_px: -1");
  writeYaml(y);
  const std::string e = loadError();
  EXPECT_NE(e.find("map.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("parameters.describe_smoothing_px"), std::string::npos) << e;
}

TEST_F(MapStoreTest, LoadRefusesAMapBuiltForOtherIntrinsics) {
  saveMap(testMap(2, false), map_dir_);
  core::Intrinsics other = testIntrinsics();
  other.fx = 520.0;
  LoadOptions o;
  o.camera = other;
  const std::string e = loadError(o);
  EXPECT_NE(e.find("intrinsics.fx"), std::string::npos) << e;
  EXPECT_NE(e.find("520"), std::string::npos) << e;
  o.camera = testIntrinsics();
  EXPECT_EQ(loadError(o), "");
}

TEST_F(MapStoreTest, LoadRefusesASegmentCountThatDisagreesWithTheFile) {
  saveMap(testMap(2, false), map_dir_);
  std::string y = yaml();
  const auto at = y.find("segments: 40");
  ASSERT_NE(at, std::string::npos);
  y.replace(at, 12, "segments: 41");
  writeYaml(y);
  const std::string e = loadError();
  EXPECT_NE(e.find("000000.lines"), std::string::npos) << e;
  EXPECT_NE(e.find("map.yaml says 41"), std::string::npos) << e;
}

TEST_F(MapStoreTest, LoadRefusesAnEdgeToAMissingKeyImage) {
  saveMap(testMap(2, false), map_dir_);
  std::string y = yaml();
  const auto at = y.find("{from: 0, to: 1}");
  ASSERT_NE(at, std::string::npos) << y;
  y.replace(at, 16, "{from: 0, to: 5}");
  writeYaml(y);
  const std::string e = loadError();
  EXPECT_NE(e.find("edges[0]"), std::string::npos) << e;
  EXPECT_NE(e.find("out of range"), std::string::npos) << e;
}

TEST_F(MapStoreTest, NavigatorLoadRefusesAMapBuiltForOtherIntrinsics) {
  saveMap(testMap(3, false), map_dir_);
  core::Intrinsics other = testIntrinsics();
  other.cy = 250.0;
  EXPECT_THROW((void)Navigator::load(map_dir_, other), MapError);
  const auto nav = Navigator::load(map_dir_, testIntrinsics());
  EXPECT_EQ(nav->map().size(), 3U);
}

TEST_F(MapStoreTest, NavigatorCommandsNothingUntilInitialLocalizationSucceeds) {
  saveMap(testMap(3, false), map_dir_);
  const auto nav = Navigator::load(map_dir_, testIntrinsics());
  const cv::Mat blank(480, 640, CV_8UC1, cv::Scalar(128));
  core::Timestamp t{};
  for (int i = 0; i < 5; ++i) {
    t += std::chrono::milliseconds(100);
    const NavStep& s = nav->feed(blank, t);
    EXPECT_EQ(s.command.v, 0.0);
    EXPECT_EQ(s.command.omega, 0.0);
    EXPECT_EQ(s.diag.state, NavState::initializing);
    EXPECT_EQ(s.diag.lines, 0);
  }
}

TEST(Fnv1a64, MatchesTheReferenceValues) {
  const std::string a = "a";
  EXPECT_EQ(fnv1a64({}), 0xcbf29ce484222325ULL);
  EXPECT_EQ(fnv1a64(std::span(reinterpret_cast<const std::uint8_t*>(a.data()), 1)), 0xaf63dc4c8601ec8cULL);
}

}  // namespace
}  // namespace linenav::map
