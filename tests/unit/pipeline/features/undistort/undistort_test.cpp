// SPDX-License-Identifier: MIT
// Undistortion before line detection: straight edges seen through a strongly distorted
// wide-angle lens (the mononav-hallway calibration) come out as single straight segments
// on the right (rho, theta) of the undistorted camera; without the hook they do not.
#include "linenav/pipeline/features/undistort.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "linenav/pipeline/features/features.hpp"
#include "linenav/pipeline/map/map_builder.hpp"
#include "linenav/pipeline/map/map_store.hpp"

namespace linenav::features {
namespace {

namespace fs = std::filesystem;

// The wide-angle calibration of the real corridor data (fx ~ 210 px on 640 px: ~113 deg).
core::Intrinsics wideAngle() {
  core::Intrinsics K;
  K.width = 640;
  K.height = 480;
  K.fx = 210.24;
  K.fy = 211.48;
  K.cx = 318.51;
  K.cy = 252.48;
  K.distortion = {0.1994, -0.2074, 0.0007, 0.0008, 0.0479};
  return K;
}

struct IdealEdge {
  cv::Point2f a;  // undistorted pixels
  cv::Point2f b;
};

// A bright frame (outer rectangle) around a dark inner rectangle, in undistorted pixels
// shifted by `shift`: eight straight edges, the outer four where the lens bends them by
// about 15 px.
struct Scene {
  cv::Rect2f outer{80.0F, 70.0F, 480.0F, 360.0F};
  cv::Rect2f inner{200.0F, 150.0F, 240.0F, 200.0F};

  [[nodiscard]] std::vector<IdealEdge> edges(cv::Point2f shift = {}) const {
    std::vector<IdealEdge> e;
    for (const cv::Rect2f& r : {outer, inner}) {
      const cv::Point2f tl = r.tl() + shift;
      const cv::Point2f br = r.br() + shift;
      const cv::Point2f tr(br.x, tl.y);
      const cv::Point2f bl(tl.x, br.y);
      e.push_back({tl, tr});
      e.push_back({tr, br});
      e.push_back({br, bl});
      e.push_back({bl, tl});
    }
    return e;
  }

  // The scene as the undistorted camera sees it, drawn at 8x and reduced (anti-aliased).
  [[nodiscard]] cv::Mat ideal(cv::Point2f shift = {}) const {
    constexpr int kUp = 8;
    cv::Mat big(480 * kUp, 640 * kUp, CV_8U, cv::Scalar(40));
    auto scaled = [&](const cv::Rect2f& r) {
      return cv::Rect(
          cv::Point(static_cast<int>(std::lround((r.x + shift.x + 0.5F) * kUp)),
                    static_cast<int>(std::lround((r.y + shift.y + 0.5F) * kUp))),
          cv::Size(static_cast<int>(std::lround(r.width * kUp)), static_cast<int>(std::lround(r.height * kUp))));
    };
    cv::rectangle(big, scaled(outer), cv::Scalar(190), cv::FILLED);
    cv::rectangle(big, scaled(inner), cv::Scalar(40), cv::FILLED);
    cv::Mat img;
    cv::resize(big, img, {640, 480}, 0, 0, cv::INTER_AREA);
    return img;
  }
};

// What the distorted camera records of an undistorted image: each distorted pixel samples
// the undistorted image where the lens model sends it.
cv::Mat distort(const cv::Mat& ideal, const core::Intrinsics& K) {
  std::vector<cv::Point2f> pixels;
  pixels.reserve(static_cast<std::size_t>(K.width) * static_cast<std::size_t>(K.height));
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) pixels.emplace_back(static_cast<float>(u), static_cast<float>(v));
  }
  const cv::Matx33d k(K.fx, 0, K.cx, 0, K.fy, K.cy, 0, 0, 1);
  const std::vector<double> d(K.distortion.begin(), K.distortion.end());
  std::vector<cv::Point2f> undistorted;
  cv::undistortPoints(pixels, undistorted, k, d, cv::noArray(), k,
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-6));
  cv::Mat map(K.height, K.width, CV_32FC2, undistorted.data());
  cv::Mat out;
  cv::remap(ideal, out, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  return out;
}

double distanceToLine(cv::Point2f p, const IdealEdge& e) {
  const cv::Point2f d = e.b - e.a;
  return std::abs(d.x * (p.y - e.a.y) - d.y * (p.x - e.a.x)) / std::hypot(d.x, d.y);
}

// The longest detected segment lying on the ideal edge (both endpoints within `tol_px` of
// its line), as a fraction of the edge length; -1 when none.
struct EdgeFit {
  int segment = -1;
  double coverage = 0.0;
};

EdgeFit fitEdge(const Features& f, const IdealEdge& e, double tol_px) {
  EdgeFit best;
  const float edge_len = std::hypot(e.b.x - e.a.x, e.b.y - e.a.y);
  for (std::size_t i = 0; i < f.segments.size(); ++i) {
    const Segment& s = f.segments[i];
    if (distanceToLine(s.a, e) > tol_px || distanceToLine(s.b, e) > tol_px) continue;
    const double c = s.length / edge_len;
    if (c > best.coverage) best = {static_cast<int>(i), c};
  }
  return best;
}

// Angle between two lines (unoriented), and the difference of their distance to the
// normalized origin, in the undistorted camera.
void expectSameLine(const Segment& s, const IdealEdge& e, const core::Intrinsics& K) {
  const Segment ideal = makeSegment(e.a, e.b, undistortedModel(K));
  const double sign = ideal.l.dot(s.l) >= 0.0 ? 1.0 : -1.0;
  const double dtheta = std::abs(std::asin(std::clamp(ideal.l[0] * s.l[1] - ideal.l[1] * s.l[0], -1.0, 1.0)));
  EXPECT_LT(dtheta, 0.006) << "theta " << s.theta << " vs ideal " << ideal.theta;
  EXPECT_LT(std::abs(sign * s.rho - ideal.rho), 0.006) << "rho " << s.rho << " vs ideal " << ideal.rho;
}

TEST(Undistortion, ModelKeepsTheCameraMatrixAndDropsTheDistortion) {
  const core::Intrinsics K = wideAngle();
  const core::Intrinsics m = undistortedModel(K);
  EXPECT_EQ(m.fx, K.fx);
  EXPECT_EQ(m.fy, K.fy);
  EXPECT_EQ(m.cx, K.cx);
  EXPECT_EQ(m.cy, K.cy);
  EXPECT_FALSE(m.hasDistortion());
  EXPECT_TRUE(K.hasDistortion());
}

TEST(Undistortion, ValidAreaExcludesTheCornersTheSensorNeverSaw) {
  const LensUndistortion lens(wideAngle());
  const cv::Mat& valid = lens.validMask();
  // This lens model sends the output corners outside the sensor; the edge centres and the
  // middle are seen.
  EXPECT_EQ(valid.at<std::uint8_t>(2, 2), 0);
  EXPECT_EQ(valid.at<std::uint8_t>(477, 637), 0);
  EXPECT_NE(valid.at<std::uint8_t>(252, 20), 0);
  EXPECT_NE(valid.at<std::uint8_t>(240, 320), 0);
  EXPECT_FALSE(lens.covers({2.0F, 2.0F}, {200.0F, 2.0F}));
  EXPECT_TRUE(lens.covers({200.0F, 200.0F}, {400.0F, 300.0F}));
}

TEST(Undistortion, DistortedStraightEdgesComeOutStraightOnTheirUndistortedLines) {
  const core::Intrinsics K = wideAngle();
  const Scene scene;
  const cv::Mat recorded = distort(scene.ideal(), K);
  const LensUndistortion lens(K);
  for (const IdealEdge& e : scene.edges()) ASSERT_TRUE(lens.covers(e.a, e.b)) << "scene edge outside the valid area";

  Extractor extractor(K);
  const Features f = extractor.extract(recorded);
  ASSERT_FALSE(f.empty());
  int edge = 0;
  for (const IdealEdge& e : scene.edges()) {
    SCOPED_TRACE("edge " + std::to_string(edge++));
    const EdgeFit fit = fitEdge(f, e, 1.5);
    ASSERT_GE(fit.segment, 0) << "no segment on the ideal edge";
    // One segment spans the edge: it was straight when detected. EDLines stops a few pixels
    // short of the corners.
    EXPECT_GT(fit.coverage, 0.85);
    const Segment& got = f.segments[static_cast<std::size_t>(fit.segment)];
    std::printf("edge %d: coverage %.3f, endpoints %.2f / %.2f px off the ideal line\n", edge - 1, fit.coverage,
                distanceToLine(got.a, e), distanceToLine(got.b, e));
    expectSameLine(f.segments[static_cast<std::size_t>(fit.segment)], e, K);
  }
  for (const Segment& s : f.segments) EXPECT_TRUE(lens.covers(s.a, s.b)) << "segment on the filled corners";
}

TEST(Undistortion, WithoutTheHookTheBentEdgesBreakOrLeaveTheirLines) {
  const core::Intrinsics K = wideAngle();
  const Scene scene;
  const cv::Mat recorded = distort(scene.ideal(), K);
  Extractor with(K);
  Extractor without(undistortedModel(K));  // the same image taken as already undistorted
  const Features fw = with.extract(recorded);
  const Features fo = without.extract(recorded);
  const std::vector<IdealEdge> edges = scene.edges();
  int straight_with = 0;
  int straight_without = 0;
  for (std::size_t i = 0; i < 4; ++i) {  // the outer, strongly bent edges
    if (fitEdge(fw, edges[i], 1.5).coverage > 0.85) ++straight_with;
    if (fitEdge(fo, edges[i], 1.5).coverage > 0.85) ++straight_without;
  }
  std::printf("outer edges found straight: %d with the hook, %d without\n", straight_with, straight_without);
  EXPECT_EQ(straight_with, 4);
  EXPECT_EQ(straight_without, 0);
}

TEST(Undistortion, MapFromDistortedIntrinsicsLoadsForTheSameCameraWithTheSameLines) {
  const core::Intrinsics K = wideAngle();
  const Scene scene;
  map::MapBuilderOptions options;
  options.source = "undistort_test";
  map::MapBuilder builder(K, options);
  for (int i = 0; i < 6; ++i) {
    const cv::Mat frame = distort(scene.ideal({static_cast<float>(3 * i), static_cast<float>(i)}), K);
    (void)builder.addFrame(frame, 0.2 * i);
  }
  const map::Map built = builder.finish();
  ASSERT_GE(built.size(), 2U);

  const fs::path dir = fs::temp_directory_path() / ("linenav-undistort-map-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  map::saveMap(built, dir);
  map::LoadOptions load;
  load.camera = K;
  const map::Map loaded = map::loadMap(dir, load);
  ASSERT_EQ(loaded.size(), built.size());
  EXPECT_TRUE(loaded.intrinsics().hasDistortion());
  for (std::size_t k = 0; k < built.size(); ++k) {
    const Features& a = built.keyImages()[k].features;
    const Features& b = loaded.keyImages()[k].features;
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_NEAR(a.segments[i].rho, b.segments[i].rho, 1e-9);
      EXPECT_NEAR(a.segments[i].theta, b.segments[i].theta, 1e-9);
    }
  }
  // A camera that claims to be distortion-free is not the camera the map was built with.
  load.camera = undistortedModel(K);
  EXPECT_THROW((void)map::loadMap(dir, load), map::MapError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace linenav::features
