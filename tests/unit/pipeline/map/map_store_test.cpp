// SPDX-License-Identifier: MIT
// The map store: a saved map loads back identical, and load refuses damaged or foreign maps
// with an error that names the file and the field.
#include "linenav/pipeline/map/map_store.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "linenav/core/durable_file.hpp"
#include "linenav/core/yaml_reader.hpp"
#include "linenav/pipeline/features/line_geometry.hpp"
#include "linenav/pipeline/map/navigator.hpp"
#include "linenav/tests/support/intrinsics.hpp"
#include "linenav/tests/support/random_features.hpp"

namespace linenav::map {
namespace {

namespace fs = std::filesystem;

Map testMap(int keys, bool images) {
  std::mt19937 rng(7);
  const core::Intrinsics K = test::testIntrinsics();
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
    k.features = test::randomFeatures(rng, K, 40 + i);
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
  // map.yaml without its seal (the sections and checksum lines).
  std::string unsealed() const {
    const std::string y = yaml();
    const auto at = y.rfind("\nsections: {");
    return y.substr(0, at + 1);
  }
  // A deliberate edit, sealed again: what a crafted or hand-repaired file looks like, so
  // the checks behind the seal are what refuses it.
  void writeResealed(const std::string& text) const { writeYaml(core::sealYaml(text)); }
  static void replaceOnce(std::string& text, const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from << " not in\n" << text;
    text.replace(at, from.size(), to);
  }

  // The message of the MapError or ConfigError that loading throws ("" if none).
  // map.yaml with one text replaced, resealed: only the edit is wrong in it.
  void editResealed(const std::string& from, const std::string& to) const {
    std::string y = unsealed();
    replaceOnce(y, from, to);
    writeResealed(y);
  }
  // A saved map of two key images, edited as editResealed does, is refused with a message
  // naming each of `parts`.
  void expectEditRefused(const std::string& from, const std::string& to,
                         std::initializer_list<const char*> parts) const {
    saveMap(testMap(2, false), map_dir_);
    editResealed(from, to);
    const std::string e = loadError();
    for (const char* part : parts) EXPECT_NE(e.find(part), std::string::npos) << e;
  }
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
  EXPECT_NE(e.find("manifest.blobs[2].fnv1a64 (key_images[2].lines)"), std::string::npos) << e;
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
  expectEditRefused("version: 3", "version: 7", {"map.yaml", "version", "unknown map format version 7"});
}

// Maps written before descriptors could be smoothed have no describe_smoothing_px: they were
// described unsmoothed, and a repeat must describe its frames the same way.
TEST_F(MapStoreTest, AMapWithoutDescribeSmoothingLoadsAsUnsmoothed) {
  saveMap(testMap(2, false), map_dir_);
  editResealed("  describe_smoothing_px: 2.5\n", "");
  EXPECT_DOUBLE_EQ(loadMap(map_dir_).params().describe_smoothing_px, 0.0);
}

TEST_F(MapStoreTest, LoadRefusesAnOutOfRangeDescribeSmoothingNamingTheKey) {
  expectEditRefused("describe_smoothing_px: 2.5", "describe_smoothing_px: -1",
                    {"map.yaml", "parameters.describe_smoothing_px"});
}

TEST_F(MapStoreTest, LoadRefusesAMapBuiltForOtherIntrinsics) {
  saveMap(testMap(2, false), map_dir_);
  core::Intrinsics other = test::testIntrinsics();
  other.fx = 520.0;
  LoadOptions o;
  o.camera = other;
  const std::string e = loadError(o);
  EXPECT_NE(e.find("intrinsics.fx"), std::string::npos) << e;
  EXPECT_NE(e.find("520"), std::string::npos) << e;
  o.camera = test::testIntrinsics();
  EXPECT_EQ(loadError(o), "");
}

TEST_F(MapStoreTest, LoadRefusesASegmentCountThatDisagreesWithTheFile) {
  expectEditRefused("segments: 40", "segments: 41", {"000000.lines", "map.yaml says 41"});
}

TEST_F(MapStoreTest, LoadRefusesAnEdgeToAMissingKeyImage) {
  expectEditRefused("{from: 0, to: 1, route: main}", "{from: 0, to: 5, route: main}", {"edges[0]", "out of range"});
}

TEST_F(MapStoreTest, NavigatorLoadRefusesAMapBuiltForOtherIntrinsics) {
  saveMap(testMap(3, false), map_dir_);
  core::Intrinsics other = test::testIntrinsics();
  other.cy = 250.0;
  EXPECT_THROW((void)Navigator::load(map_dir_, other), MapError);
  const auto nav = Navigator::load(map_dir_, test::testIntrinsics());
  EXPECT_EQ(nav->map().size(), 3U);
}

TEST_F(MapStoreTest, NavigatorCommandsNothingUntilInitialLocalizationSucceeds) {
  saveMap(testMap(3, false), map_dir_);
  const auto nav = Navigator::load(map_dir_, test::testIntrinsics());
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

// The example: fx changed from 500 to 9500 loaded without complaint.
TEST_F(MapStoreTest, LoadRefusesAMapYamlWithOneByteChangedNamingTheSection) {
  saveMap(testMap(3, false), map_dir_);
  const std::string original = yaml();
  std::string y = original;
  replaceOnce(y, "fx: 500", "fx: 9500");
  writeYaml(y);
  std::string e = loadError();
  EXPECT_NE(e.find("map.yaml: intrinsics: changed after the file was written"), std::string::npos) << e;
  y = original;
  replaceOnce(y, "x: 0.59999999999999998", "x: 0.69999999999999998");  // key image 2's pose
  writeYaml(y);
  e = loadError();
  EXPECT_NE(e.find("map.yaml: key_images: changed after the file was written"), std::string::npos) << e;
  // One flipped bit anywhere, the seal's own lines included: every position refused. The
  // sweep runs on the seal check the loader applies first (in memory: a few of these go
  // through the disk above and below).
  for (std::size_t at = 0; at < original.size(); ++at) {
    std::string flipped = original;
    flipped[at] = static_cast<char>(flipped[at] ^ 0x04);
    const core::SealCheck c = core::checkSeal(flipped);
    EXPECT_FALSE(c.ok) << "byte " << at << " ('" << original[at] << "') flipped and the seal still holds";
    EXPECT_FALSE(c.field.empty() || c.what.empty()) << "byte " << at;
  }
  for (const std::size_t at : {std::size_t{0}, original.size() / 3, original.size() - 2}) {
    std::string flipped = original;
    flipped[at] = static_cast<char>(flipped[at] ^ 0x04);
    writeYaml(flipped);
    EXPECT_NE(loadError().find("map.yaml: "), std::string::npos) << "byte " << at;
  }
  writeYaml(original);
  EXPECT_EQ(loadError(), "");
}

// The example: cut at an entry boundary, map.yaml loaded as 3 key images, 0 edges.
TEST_F(MapStoreTest, LoadRefusesATruncatedMapYaml) {
  saveMap(testMap(4, false), map_dir_);
  const std::string original = yaml();
  const auto edges = original.find("\nedges:");
  ASSERT_NE(edges, std::string::npos);
  for (const std::size_t cut : {edges + 1, original.find("  - id: 3"), original.size() - 1, original.size() / 2}) {
    writeYaml(original.substr(0, cut));
    const std::string e = loadError();
    EXPECT_NE(e.find("map.yaml: checksum: missing"), std::string::npos) << "cut at " << cut << ": " << e;
    EXPECT_NE(e.find("truncated"), std::string::npos) << e;
  }
  writeYaml(original + "edges: []\n");
  const std::string e = loadError();
  EXPECT_NE(e.find("checksum: the checksum line is not the file's last line"), std::string::npos) << e;
}

TEST_F(MapStoreTest, LoadRefusesManifestCountsThatDifferFromTheEntries) {
  saveMap(testMap(3, false), map_dir_);
  const std::string original = unsealed();
  std::string y = original;
  replaceOnce(y, "  key_images: 3\n", "  key_images: 4\n");
  writeResealed(y);
  std::string e = loadError();
  EXPECT_NE(e.find("map.yaml: manifest.key_images = 4 but key_images lists 3"), std::string::npos) << e;
  y = original;
  replaceOnce(y, "  edges: 2\n", "  edges: 1\n");
  writeResealed(y);
  e = loadError();
  EXPECT_NE(e.find("map.yaml: manifest.edges = 1 but edges lists 2"), std::string::npos) << e;
  // A key image naming a file the manifest does not list.
  y = original;
  replaceOnce(y, "lines: keys/000001.lines", "lines: keys/000009.lines");
  writeResealed(y);
  e = loadError();
  EXPECT_NE(e.find("key_images[1].lines = keys/000009.lines: not listed in manifest.blobs"), std::string::npos) << e;
  // A listed blob nothing refers to.
  y = original;
  replaceOnce(y, "lines: keys/000002.lines", "lines: keys/000001.lines");
  writeResealed(y);
  e = loadError();
  EXPECT_NE(e.find("key_images[2].lines = keys/000001.lines: already used"), std::string::npos) << e;
}

// The examples: /etc/passwd was opened and /dev/zero read until 1.1 GB of memory.
TEST_F(MapStoreTest, LoadRefusesBlobPathsOutsideTheMapNamingTheField) {
  saveMap(testMap(2, false), map_dir_);
  const std::string original = unsealed();
  for (const std::string& bad : {std::string("/etc/passwd"), std::string("/dev/zero"),
                                 std::string("../../../../../../dev/zero"), std::string("keys/../../outside.lines")}) {
    std::string y = original;
    replaceOnce(y, "{file: keys/000000.lines,", "{file: " + bad + ",");
    replaceOnce(y, "lines: keys/000000.lines", "lines: " + bad);
    writeResealed(y);
    const std::string e = loadError();
    EXPECT_NE(e.find("map.yaml:"), std::string::npos) << bad << ": " << e;
    EXPECT_NE(e.find("manifest.blobs[0].file"), std::string::npos) << bad << ": " << e;
    EXPECT_NE(e.find(bad.front() == '/' ? "an absolute path" : "'..' would leave the directory"), std::string::npos)
        << bad << ": " << e;
  }
}

TEST_F(MapStoreTest, LoadRefusesABlobThatIsALinkADeviceOrAFifoBeforeReadingIt) {
  saveMap(testMap(2, true), map_dir_);
  const fs::path lines = map_dir_ / "keys" / "000000.lines";
  fs::remove(lines);
  fs::create_symlink("/dev/zero", lines);
  std::string e = loadError();
  EXPECT_NE(e.find("000000.lines: is a symbolic link"), std::string::npos) << e;
  EXPECT_NE(e.find("manifest.blobs[0], named by key_images[0].lines"), std::string::npos) << e;
  fs::remove(lines);
  ASSERT_EQ(::mkfifo(lines.c_str(), 0600), 0);
  e = loadError();  // must not block on the FIFO
  EXPECT_NE(e.find("000000.lines: is a FIFO, expected a regular file"), std::string::npos) << e;
  // A link to a regular file of the right size is refused too: the map holds its own files.
  saveMap(testMap(2, true), map_dir_);
  const fs::path copy = dir_ / "elsewhere.png";
  fs::copy_file(map_dir_ / "keys" / "000001.png", copy);
  fs::remove(map_dir_ / "keys" / "000001.png");
  fs::create_symlink(copy, map_dir_ / "keys" / "000001.png");
  e = loadError();
  EXPECT_NE(e.find("000001.png: is a symbolic link"), std::string::npos) << e;
  // ... even when images are not loaded: the checks need no reading.
  LoadOptions no_images;
  no_images.images = false;
  e = loadError(no_images);
  EXPECT_NE(e.find("000001.png: is a symbolic link"), std::string::npos) << e;
  // A linked keys/ directory is refused like a linked file.
  saveMap(testMap(2, false), map_dir_);
  fs::rename(map_dir_ / "keys", dir_ / "keys-elsewhere");
  fs::create_directory_symlink(dir_ / "keys-elsewhere", map_dir_ / "keys");
  e = loadError();
  EXPECT_NE(e.find("keys: is a symbolic link, expected a directory"), std::string::npos) << e;
}

TEST_F(MapStoreTest, LoadRefusesAVersion1MapWithTheCommandThatRebuildsIt) {
  saveMap(testMap(2, false), map_dir_);
  std::string y = unsealed();
  replaceOnce(y, "version: 3", "version: 1");
  writeYaml(y);
  const std::string e = loadError();
  EXPECT_NE(e.find("map.yaml: version: map format version 1 has no checksum"), std::string::npos) << e;
  EXPECT_NE(e.find("linenav map build RECORDING MAP (it was built from unit test)"), std::string::npos) << e;
}

TEST_F(MapStoreTest, SaveRemovesTemporaryDirectoriesOfKilledSaves) {
  // A process that has ended: its pid names a save that can no longer be running.
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) ::_exit(0);
  ASSERT_EQ(::waitpid(child, nullptr, 0), child);
  const auto old = fs::file_time_type::clock::now() - std::chrono::hours(1);
  const fs::path stale = dir_ / (".map.tmp-" + std::to_string(child) + "-42");
  const fs::path running = dir_ / ".map.tmp-1-42";  // pid 1 is alive: its save may be running
  const fs::path other = dir_ / (".other.tmp-" + std::to_string(child) + "-42");
  for (const fs::path& p : {stale, running, other}) {
    fs::create_directories(p / "keys");
    std::ofstream(p / "map.yaml") << "half";
    fs::last_write_time(p, old);
  }
  saveMap(testMap(2, false), map_dir_);
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(fs::exists(running));
  EXPECT_TRUE(fs::exists(other)) << "another map's leftovers are its own save's to remove";
  EXPECT_EQ(loadMap(map_dir_).size(), 2U);
}

TEST(Fnv1a64, MatchesTheReferenceValues) {
  const std::string a = "a";
  EXPECT_EQ(fnv1a64({}), 0xcbf29ce484222325ULL);
  EXPECT_EQ(fnv1a64(std::span(reinterpret_cast<const std::uint8_t*>(a.data()), 1)), 0xaf63dc4c8601ec8cULL);
}

}  // namespace
}  // namespace linenav::map
