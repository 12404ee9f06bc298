// SPDX-License-Identifier: MIT
// The real corridor (LINENAV_REAL_DATA/mononav-hallway: 91 colour frames of a drone flying
// 8.8 m down a university corridor through a wide-angle, strongly distorted lens; see its
// README): imported as a recording, mapped by key image selection (Sec. II-C) and every
// frame localized by initial localization (Sec. II-D).
//
// A frame f counts as "bracketed" when the chosen pair satisfies
//   key(I_P).frame <= f <= key(I_N).frame
// and as "adjacent" when it satisfies the same with the pair widened by one key image on
// each side,
//   key(I_P - 1).frame <= f <= key(I_N + 1).frame
// (clamped at the ends of the map): the chosen pair is the bracketing pair or one of its two
// neighbouring pairs. Targets: >= 90 % adjacent with the map of all frames, >= 80 % adjacent
// for the odd frames against a map of the even frames only (frames the map never saw).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "linenav/drivers/camera/image_import.hpp"
#include "linenav/drivers/camera/recording.hpp"
#include "linenav/pipeline/map/localizer.hpp"
#include "linenav/pipeline/map/map_builder.hpp"

namespace linenav {
namespace {

namespace fs = std::filesystem;

const fs::path kHallway = fs::path(LINENAV_REAL_DATA_DIR) / "mononav-hallway";

// The paper's key image criteria (min three-view matches 20, inlier ratio 0.5) and every
// other option at its default.
map::MapBuilderOptions builderOptions() {
  map::MapBuilderOptions o;
  o.keep_images = false;
  o.source = kHallway.string();
  return o;
}

// The imported recording and the lines of every frame, made once per test process.
struct Hallway {
  fs::path dir;
  camera::ImportResult import;
  std::vector<cv::Mat> frames;
  std::vector<double> times;
  std::vector<features::Features> features;

  Hallway() : dir(fs::temp_directory_path() / ("linenav-real-hallway-" + std::to_string(::getpid()))) {
    fs::remove_all(dir);
    camera::ImportOptions o;
    o.images = kHallway / "frames";
    o.intrinsics = kHallway / "intrinsics.json";
    o.poses = kHallway / "poses";
    o.rate_hz = 5.0;
    o.out = dir / "recording";
    import = camera::importImages(o);
    const camera::RecordingReader rec(o.out.string());
    features::Extractor extractor(rec.meta().intrinsics, builderOptions().extractor);
    for (std::size_t i = 0; i < rec.size(); ++i) {
      cv::Mat gray;
      rec.frame(i, gray);
      frames.push_back(gray);
      times.push_back(1e-9 * static_cast<double>(rec.rows()[i].capture_ns));
      features.push_back(extractor.extract(gray));
    }
  }
  ~Hallway() { fs::remove_all(dir); }
};

Hallway& hallway() {
  static Hallway h;
  return h;
}

// Map of the given frames (indices into the sequence), in order.
map::Map buildMap(const std::vector<int>& frames) {
  Hallway& h = hallway();
  map::MapBuilder builder(h.import.intrinsics, builderOptions());
  for (int f : frames)
    (void)builder.addFrame(h.frames[static_cast<std::size_t>(f)], h.times[static_cast<std::size_t>(f)]);
  return builder.finish();
}

struct Score {
  int frames = 0;
  int localized = 0;
  int bracketed = 0;
  int adjacent = 0;
  [[nodiscard]] double pct(int n) const { return frames > 0 ? 100.0 * n / frames : 0.0; }
};

// Initial localization of `queries` against `m`, whose key image k came from sequence frame
// teach[key(k).frame].
Score localizeAll(const map::Map& m, const std::vector<int>& teach, const std::vector<int>& queries,
                  const char* label) {
  Hallway& h = hallway();
  map::Localizer localizer(m);
  const int last = static_cast<int>(m.size()) - 1;
  auto seqFrame = [&](int id) { return teach[static_cast<std::size_t>(m.key(std::clamp(id, 0, last)).frame)]; };
  Score s;
  std::string misses;
  for (int f : queries) {
    ++s.frames;
    const map::InitialResult r = localizer.initial(h.features[static_cast<std::size_t>(f)]);
    if (!r.ok) {
      misses += " " + std::to_string(f) + "(not localized)";
      continue;
    }
    ++s.localized;
    const int P = r.placement.I_P;
    const int N = r.placement.I_N;
    const bool in = seqFrame(P) <= f && f <= seqFrame(N);
    const bool near = seqFrame(P - 1) <= f && f <= seqFrame(N + 1);
    s.bracketed += in ? 1 : 0;
    s.adjacent += near ? 1 : 0;
    if (!near)
      misses += " " + std::to_string(f) + "->[" + std::to_string(seqFrame(P)) + "," + std::to_string(seqFrame(N)) + "]";
  }
  std::printf(
      "%s: %zu key images, %d frames localized: %d/%d (%.1f %%), bracketed %d (%.1f %%), "
      "bracketed or adjacent %d (%.1f %%)\n",
      label, m.size(), s.frames, s.localized, s.frames, s.pct(s.localized), s.bracketed, s.pct(s.bracketed), s.adjacent,
      s.pct(s.adjacent));
  std::printf("  key image frames:");
  for (const map::KeyImage& k : m.keyImages()) std::printf(" %d", teach[static_cast<std::size_t>(k.frame)]);
  std::printf("\n  neither bracketed nor adjacent:%s\n", misses.empty() ? " none" : misses.c_str());
  return s;
}

TEST(MononavHallway, ImportKeepsEveryFrameWithItsPoseAndTheLensDistortion) {
  const Hallway& h = hallway();
  ASSERT_EQ(h.import.frames, 91);
  EXPECT_TRUE(h.import.poses);
  EXPECT_EQ(h.import.intrinsics.width, 640);
  EXPECT_EQ(h.import.intrinsics.height, 480);
  EXPECT_NEAR(h.import.intrinsics.fx, 210.24, 0.01);
  EXPECT_TRUE(h.import.intrinsics.hasDistortion());
  EXPECT_EQ(h.import.images.front().filename(), "crazyflie_frame-000000.rgb.jpg");
  EXPECT_EQ(h.import.images.back().filename(), "crazyflie_frame-000090.rgb.jpg");
  const camera::RecordingReader rec((h.dir / "recording").string());
  ASSERT_TRUE(rec.rows().back().ground_truth);
  // README: the drone flies about 8.8 m.
  double path = 0.0;
  for (std::size_t i = 1; i < rec.size(); ++i) {
    path += std::hypot(rec.rows()[i].ground_truth->x - rec.rows()[i - 1].ground_truth->x,
                       rec.rows()[i].ground_truth->y - rec.rows()[i - 1].ground_truth->y);
  }
  std::printf("ground-plane path length from the poses: %.2f m\n", path);
  EXPECT_NEAR(path, 8.8, 1.0);
  std::size_t lines = 0;
  for (const features::Features& f : h.features) lines += f.size();
  std::printf("mean lines per undistorted frame: %.1f\n", static_cast<double>(lines) / 91.0);
  EXPECT_GT(lines / 91, 50U);
}

TEST(MononavHallway, AllFramesMapPlacesAtLeast90PercentOfFramesInOrNextToTheirPair) {
  std::vector<int> all(hallway().frames.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  const map::Map m = buildMap(all);
  ASSERT_GE(m.size(), 2U);
  const Score s = localizeAll(m, all, all, "map of all 91 frames, every frame");
  EXPECT_GE(s.pct(s.adjacent), 90.0);
}

TEST(MononavHallway, EvenFramesMapPlacesAtLeast80PercentOfTheUnseenOddFrames) {
  std::vector<int> even;
  std::vector<int> odd;
  for (int i = 0; i < static_cast<int>(hallway().frames.size()); ++i) (i % 2 == 0 ? even : odd).push_back(i);
  const map::Map m = buildMap(even);
  ASSERT_GE(m.size(), 2U);
  const Score s = localizeAll(m, even, odd, "map of the 46 even frames, the 45 odd frames");
  EXPECT_GE(s.pct(s.adjacent), 80.0);
}

}  // namespace
}  // namespace linenav
