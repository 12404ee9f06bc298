// SPDX-License-Identifier: MIT
// The rendered worlds give a line detector what a real building gives it: OpenCV's
// EdgeDrawing (default parameters) finds many straight segments >= 20 px at fixed poses
// along the taught paths.
#include <gtest/gtest.h>

#include <opencv2/ximgproc/edge_drawing.hpp>

#include <cstdio>

#include "linenav/drivers/sim/renderer.hpp"
#include "linenav/drivers/sim/world.hpp"

namespace linenav::sim {
namespace {

int countSegments(const cv::Mat& gray, double min_length) {
  cv::Ptr<cv::ximgproc::EdgeDrawing> ed = cv::ximgproc::createEdgeDrawing();
  ed->detectEdges(gray);
  std::vector<cv::Vec4f> lines;
  ed->detectLines(lines);
  int n = 0;
  for (const cv::Vec4f& l : lines) {
    if (std::hypot(l[2] - l[0], l[3] - l[1]) >= min_length) ++n;
  }
  return n;
}

void expectSegmentsAlongPath(const std::string& world, const std::vector<double>& fractions, int minimum) {
  Renderer renderer(buildScene(loadWorld(findWorld(world))), defaultIntrinsics());
  const Path& path = renderer.scene().path;
  cv::Mat image;
  for (double f : fractions) {
    const double along = f * path.length();
    const Path::Projection proj = path.project(path.pointAt(along + 0.01));
    const Eigen::Vector2d p = path.pointAt(along);
    renderer.render({p.x(), p.y(), proj.heading}, image);
    const int n = countSegments(image, 20.0);
    std::printf("%s at %.1f m (%.2f, %.2f, %.2f): %d segments >= 20 px\n", world.c_str(), along, p.x(), p.y(),
                proj.heading, n);
    EXPECT_GE(n, minimum) << world << " at " << along << " m along the path";
  }
}

TEST(EdgeDrawingOnRenderedFrames, CorridorFramesHaveAtLeast150Segments) {
  expectSegmentsAlongPath("corridor", {0.0, 0.15, 0.5, 0.7, 0.88}, 150);
}

TEST(EdgeDrawingOnRenderedFrames, RoomFramesHaveAtLeast100Segments) {
  expectSegmentsAlongPath("room", {0.0, 0.2, 0.45, 0.7, 0.9}, 100);
}

}  // namespace
}  // namespace linenav::sim
