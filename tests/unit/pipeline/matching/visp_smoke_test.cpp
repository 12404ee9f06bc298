// SPDX-License-Identifier: MIT
// Smoke test on a real image sequence: Debian's visp-images-data ships a 640x480 sequence of a
// hand-held camera around a cube (mbt/cube/image%04d.pgm). Detection and two-view matching run
// between consecutive frames; the mean number of matches per pair is printed and must stay
// above the level measured when this test was written.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "linenav/pipeline/features/features.hpp"
#include "linenav/pipeline/matching/match.hpp"

namespace linenav::matching {
namespace {

const char* const kSequence = "/usr/share/visp-images-data/ViSP-images/mbt/cube/image%04d.pgm";

std::string framePath(int i) {
  char buf[256];
  std::snprintf(buf, sizeof buf, kSequence, i);
  return buf;
}

double meanMatches(features::DescriptorKind kind, int& pairs, int& mean_lines) {
  core::Intrinsics K;  // the sequence's calibration is not needed for 2D matching; nominal values
  K.width = 640;
  K.height = 480;
  K.fx = K.fy = 600.0;
  K.cx = 320.0;
  K.cy = 240.0;
  features::ExtractorOptions o;
  o.descriptor = kind;
  features::Extractor ex(K, o);
  Matcher matcher;
  features::Features prev;
  features::Features cur;
  std::vector<Match> m;
  long total = 0;
  long lines = 0;
  pairs = 0;
  int frames = 0;
  for (int i = 0; i < 40; ++i) {
    const cv::Mat img = cv::imread(framePath(i), cv::IMREAD_GRAYSCALE);
    if (img.empty()) break;
    ex.extract(img, cur);
    lines += static_cast<long>(cur.size());
    ++frames;
    if (!prev.empty()) {
      matcher.match2(prev, cur, m);
      total += static_cast<long>(m.size());
      ++pairs;
    }
    std::swap(prev, cur);
  }
  mean_lines = frames ? static_cast<int>(lines / frames) : 0;
  return pairs ? static_cast<double>(total) / pairs : 0.0;
}

TEST(VispCubeSequence, ConsecutiveFramesShareManyLineMatches) {
  if (!std::filesystem::exists(framePath(0))) {
    GTEST_SKIP() << "visp-images-data is not installed (" << framePath(0) << ")";
  }
  for (auto kind : {features::DescriptorKind::FastLbd, features::DescriptorKind::OpenCvLbd}) {
    int pairs = 0;
    int lines = 0;
    const double mean = meanMatches(kind, pairs, lines);
    const char* name = kind == features::DescriptorKind::FastLbd ? "FastLbd" : "OpenCvLbd";
    std::printf("%s: %d consecutive pairs, %d lines per frame, %.1f matches per pair\n", name, pairs, lines,
                mean);
    EXPECT_GE(pairs, 39) << name;
    EXPECT_GE(mean, 65.0) << name;  // measured 81.9 (FastLbd) and 81.8 (OpenCV LBD), 93 lines per frame
  }
}

}  // namespace
}  // namespace linenav::matching
