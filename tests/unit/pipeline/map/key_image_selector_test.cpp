// SPDX-License-Identifier: MIT
// Key image selection (Sec. II-C) on crafted sequences: a camera panning over a synthetic
// scene of rectangles, seen through a 640x480 window that moves a few pixels per frame.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <random>

#include "linenav/pipeline/map/key_image_selector.hpp"
#include "linenav/pipeline/map/map_builder.hpp"

namespace linenav::map {
namespace {

core::Intrinsics testIntrinsics() {
  core::Intrinsics K;
  K.fx = 500.0;
  K.fy = 500.0;
  K.cx = 319.5;
  K.cy = 239.5;
  return K;
}

// A wide scene with many rectangles of distinct grey levels and sizes (every edge a line).
cv::Mat panorama(int width) {
  std::mt19937 rng(3);
  cv::Mat img(480, width, CV_8UC1, cv::Scalar(90));
  std::uniform_int_distribution<int> x(0, width - 40);
  std::uniform_int_distribution<int> y(0, 440);
  std::uniform_int_distribution<int> w(25, 140);
  std::uniform_int_distribution<int> grey(20, 235);
  for (int i = 0; i < width / 6; ++i) {
    const int x0 = x(rng);
    const int y0 = y(rng);
    cv::rectangle(img, cv::Rect(x0, y0, w(rng), w(rng)), cv::Scalar(grey(rng)), cv::FILLED, cv::LINE_AA);
  }
  cv::GaussianBlur(img, img, {3, 3}, 0.8);
  return img;
}

std::vector<MapFrame> panSequence(int frames, int step_px) {
  const cv::Mat scene = panorama(640 + frames * step_px + 1);
  features::Extractor extractor(testIntrinsics());
  std::vector<MapFrame> out;
  for (int i = 0; i < frames; ++i) {
    MapFrame f;
    f.index = i;
    f.time_s = 0.1 * i;
    const cv::Mat view = scene(cv::Rect(i * step_px, 0, 640, 480)).clone();
    extractor.extract(view, f.features);
    out.push_back(std::move(f));
  }
  return out;
}

TEST(KeyImageSelector, FirstAndLastFrameAreKeyImagesOfAStillSequence) {
  std::vector<MapFrame> frames = panSequence(1, 0);
  ASSERT_GT(frames[0].features.size(), 60U) << "the crafted scene must be rich in lines";
  std::vector<MapFrame> still;
  for (int i = 0; i < 8; ++i) {
    MapFrame f = frames[0];
    f.index = i;
    still.push_back(f);
  }
  const std::vector<SelectedKey> keys = selectKeyImages(still);
  ASSERT_EQ(keys.size(), 2U);
  EXPECT_EQ(keys[0].frame.index, 0);
  EXPECT_EQ(keys[0].reason, KeyReason::first);
  EXPECT_EQ(keys[1].frame.index, 7);
  EXPECT_EQ(keys[1].reason, KeyReason::last);
}

TEST(KeyImageSelector, EveryFrameBecomesAKeyImageWhenNoTripletCountIsEnough) {
  SelectorParams p;
  p.min_three_view_matches = 1000000;
  p.min_three_view_fraction = 0.0;  // the paper's absolute criterion alone
  const std::vector<SelectedKey> keys = selectKeyImages(panSequence(6, 4), p);
  ASSERT_EQ(keys.size(), 6U);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(keys[static_cast<std::size_t>(i)].frame.index, i);
  // Frames 1..4 were chosen as I_c-1 when I_c (one frame later) lacked triplets.
  for (int i = 1; i < 5; ++i) EXPECT_EQ(keys[static_cast<std::size_t>(i)].reason, KeyReason::few_matches);
}

TEST(KeyImageSelector, KeyImageAddedWhenThreeViewMatchesBelow20) {
  const int n = 60;
  const std::vector<MapFrame> frames = panSequence(n, 12);
  const std::vector<SelectedKey> keys = selectKeyImages(frames);
  ASSERT_GE(keys.size(), 3U);
  EXPECT_EQ(keys.front().frame.index, 0);
  EXPECT_EQ(keys.back().frame.index, n - 1);
  // Tracking carries the lines of I_k over several frames, but a 12 px/frame pan loses half
  // of the view every ~27 frames, so there must be new key images, and not at every frame.
  EXPECT_LE(keys.size(), static_cast<std::size_t>(n / 3));
  for (std::size_t i = 1; i + 1 < keys.size(); ++i) {
    EXPECT_GT(keys[i].frame.index, keys[i - 1].frame.index);
    EXPECT_TRUE(keys[i].reason == KeyReason::few_matches || keys[i].reason == KeyReason::low_inlier_ratio);
    EXPECT_TRUE(keys[i].three_view_matches < 20 || keys[i].inlier_ratio < 0.5)
        << "key " << i << ": " << keys[i].three_view_matches << " triplets, ratio " << keys[i].inlier_ratio;
  }
}

TEST(KeyImageSelector, TrackedLinesOnlyShrinkBetweenKeyImagesInThePapersScheme) {
  SelectorParams p;
  p.rematch_key_lines = false;
  KeyImageSelector s(p);
  std::vector<MapFrame> frames = panSequence(20, 6);
  int previous = -1;
  for (MapFrame& f : frames) {
    const bool key = s.feed(std::move(f)).has_value();
    // {M_kcc} becomes {M_kcp}: without a new key image the tracked set cannot grow.
    if (!key && previous >= 0) {
      ASSERT_TRUE(s.lastStats().checked);
      EXPECT_LE(s.lastStats().three_view, previous);
    }
    previous = (key || !s.lastStats().checked) ? -1 : s.lastStats().three_view;
  }
}

// A frame whose right half is covered (an occluder, or the detector missing the lines): the
// lines of I_k there drop out of {M_kcc} for that frame. With rematch_key_lines they are
// matched again once visible; in the paper's scheme they are gone until the next key image.
int tripletsAfterOneOccludedFrame(bool rematch) {
  const int step = 4;
  const cv::Mat scene = panorama(640 + 6 * step + 1);
  features::Extractor extractor(testIntrinsics());
  SelectorParams p;
  p.rematch_key_lines = rematch;
  p.min_three_view_matches = 5;
  KeyImageSelector s(p);
  int last = -1;
  for (int i = 0; i < 6; ++i) {
    MapFrame f;
    f.index = i;
    cv::Mat view = scene(cv::Rect(i * step, 0, 640, 480)).clone();
    if (i == 3) view(cv::Rect(320, 0, 320, 480)).setTo(cv::Scalar(90));
    extractor.extract(view, f.features);
    EXPECT_FALSE(s.feed(std::move(f)).has_value() && i > 0) << "frame " << i << " caused a key image";
    last = s.lastStats().three_view;
  }
  return last;
}

TEST(KeyImageSelector, RematchingRecoversKeyLinesMissedInOneFrame) {
  const int paper = tripletsAfterOneOccludedFrame(false);
  const int rematched = tripletsAfterOneOccludedFrame(true);
  ASSERT_GT(paper, 0);
  // The covered half holds about half of the lines.
  EXPECT_GT(rematched, paper + paper / 2) << "paper's scheme " << paper << ", rematched " << rematched;
}

// A bare scene (a few rectangles: fewer than 20 lines in view, like a corridor corner's
// wall) panned slowly: I_k shares fewer than 20 lines even with the next frame, so the
// paper's absolute criterion alone makes every frame a key image; with the relative
// criterion the lines are tracked on until their count really drops.
std::vector<MapFrame> barePan(int frames, int step_px) {
  cv::Mat scene(480, 640 + frames * step_px + 1, CV_8UC1, cv::Scalar(90));
  // Rectangles of distinct sizes, grey levels and inner patterns, so that their edges have
  // distinct descriptors.
  const int x[] = {40, 190, 330, 470, 560};
  const int w[] = {60, 110, 80, 70, 50};
  const int h[] = {170, 90, 140, 60, 120};
  for (int i = 0; i < 5; ++i) {
    const cv::Rect r(x[i], 100 + 55 * i, w[i], h[i]);
    cv::rectangle(scene, r, cv::Scalar(20 + 45 * i), cv::FILLED, cv::LINE_AA);
    cv::circle(scene, (r.tl() + r.br()) / 2, 8 + 4 * i, cv::Scalar(235 - 40 * i), cv::FILLED, cv::LINE_AA);
  }
  cv::GaussianBlur(scene, scene, {3, 3}, 0.8);
  features::Extractor extractor(testIntrinsics());
  std::vector<MapFrame> out;
  for (int i = 0; i < frames; ++i) {
    MapFrame f;
    f.index = i;
    extractor.extract(scene(cv::Rect(i * step_px, 0, 640, 480)).clone(), f.features);
    out.push_back(std::move(f));
  }
  return out;
}

TEST(KeyImageSelector, ABareViewDoesNotMakeEveryFrameAKeyImage) {
  const std::vector<MapFrame> frames = barePan(12, 3);
  ASSERT_GE(frames[0].features.size(), 13U);
  SelectorParams paper;
  paper.min_three_view_fraction = 0.0;
  const std::size_t absolute = selectKeyImages(frames, paper).size();
  const std::size_t relative = selectKeyImages(frames).size();
  {
    // The precondition: three-view matches exist (>= 13) but stay below the paper's 20.
    KeyImageSelector probe;
    for (int i = 0; i < 3; ++i) (void)probe.feed(frames[static_cast<std::size_t>(i)]);
    ASSERT_GE(probe.lastStats().three_view, 13);
    ASSERT_LT(probe.lastStats().three_view, 20);
  }
  EXPECT_EQ(absolute, frames.size());
  EXPECT_LE(relative, 3U) << "first, last and at most one in between";
}

TEST(MapBuilder, BuildsALinearGraphOfTheSelectedKeyImages) {
  const cv::Mat scene = panorama(640 + 40 * 12 + 1);
  MapBuilder b(testIntrinsics());
  int reported = 0;
  for (int i = 0; i < 40; ++i) {
    if (b.addFrame(scene(cv::Rect(i * 12, 0, 640, 480)), 0.1 * i, core::Pose2{0.01 * i, 0.0, 0.0})) ++reported;
  }
  const Map m = b.finish();
  EXPECT_EQ(static_cast<int>(m.size()), reported + 1);
  ASSERT_GE(m.size(), 2U);
  EXPECT_EQ(m.edges().size(), m.size() - 1);
  for (std::size_t i = 0; i + 1 < m.size(); ++i) EXPECT_EQ(m.next(static_cast<int>(i)), static_cast<int>(i) + 1);
  EXPECT_EQ(m.keyImages().back().frame, 39);
  EXPECT_FALSE(m.keyImages().front().image.empty());
  ASSERT_TRUE(m.keyImages().back().pose.has_value());
  EXPECT_DOUBLE_EQ(m.keyImages().back().pose->x, 0.39);
}

}  // namespace
}  // namespace linenav::map
