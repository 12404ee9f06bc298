// SPDX-License-Identifier: MIT
// Renderer ground truth: points land where the pinhole model puts them, edges render at
// their projected sub-pixel position as single straight steps, nearer surfaces hide farther
// ones, and surfaces crossing the camera plane are clipped, not wrapped around.
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>

#include <cmath>
#include <numeric>

#include "linenav/drivers/sim/renderer.hpp"
#include "linenav/drivers/sim/world.hpp"

namespace linenav::sim {
namespace {

// A 6 m wide wall facing -x at x = 4 with a dark rectangle on it, floor below.
Scene wallScene(double rect_y0, double rect_y1, double rect_z0, double rect_z1, bool with_box = false) {
  Scene s;
  const int bright = s.addTexture({TextureKind::Plaster, 0, 0, 0, 0});
  const int dark = s.addTexture({TextureKind::Skirting, 0, 0, 0, 0});
  auto wall = [&](double x, double y0, double y1, double z0, double z1, int tex, const char* tag) {
    // Visible from -x: looking along +x, right is -y, so the top-left corner is at y1.
    Patch p;
    p.origin = {x, y1, z1};
    p.u = {0, -1, 0};
    p.v = {0, 0, -1};
    p.width = y1 - y0;
    p.height = z1 - z0;
    p.texture = tex;
    p.tag = tag;
    s.patches.push_back(p);
  };
  wall(4.0, -3.0, 3.0, 0.0, 3.0, bright, "wall");
  wall(3.99, rect_y0, rect_y1, rect_z0, rect_z1, dark, "rect");
  if (with_box) {
    BoxDesc box;
    box.id = "b";
    box.center = {2.0, 0.0};
    box.size = {0.3, 0.4, 1.2};
    WorldDesc w;
    w.boxes.push_back(box);
    // Reuse the world's box builder through a tiny world.
    w.walls.clear();
    const Scene boxes = buildScene(w);
    for (const Patch& p : boxes.patches) {
      Patch q = p;
      q.texture = s.addTexture(boxes.textures[static_cast<std::size_t>(p.texture)]);
      s.patches.push_back(q);
    }
  }
  return s;
}

double meanOver(const cv::Mat& img, cv::Rect r) { return cv::mean(img(r))[0]; }

TEST(Projection, OpticalAxisAndOffsetsFollowThePinholeModel) {
  const core::Intrinsics k = defaultIntrinsics();
  CameraMount mount{0.5, 0.13, 0.0};
  Renderer r(Scene{}, k, mount);
  const core::Pose2 robot{1.0, 2.0, 0.0};
  // The camera centre is delta ahead of the robot, at height h.
  const auto ahead = r.project({1.0 + 0.13 + 3.0, 2.0, 0.5}, robot);
  ASSERT_TRUE(ahead);
  EXPECT_NEAR(ahead->x(), k.cx, 1e-9);
  EXPECT_NEAR(ahead->y(), k.cy, 1e-9);
  // 1 m to the left and 0.5 m up at 4 m: u = cx - fx / 4, v = cy - fy / 8.
  const auto p = r.project({1.13 + 4.0, 3.0, 1.0}, robot);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->x(), k.cx - k.fx / 4.0, 1e-9);
  EXPECT_NEAR(p->y(), k.cy - k.fy / 8.0, 1e-9);
  EXPECT_FALSE(r.project({0.0, 2.0, 0.5}, robot).has_value()) << "behind the camera";
}

TEST(Projection, HeadingAndTiltRotateTheView) {
  const core::Intrinsics k = defaultIntrinsics();
  const double tilt = std::atan2(1.0, 2.0);
  Renderer r(Scene{}, k, CameraMount{0.5, 0.13, tilt});
  const core::Pose2 robot{0.0, 0.0, M_PI / 2};  // facing +y
  // 2 m ahead of the camera and 1 m above it lies on the tilted optical axis.
  const auto p = r.project({0.0, 0.13 + 2.0, 1.5}, robot);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->x(), k.cx, 1e-9);
  EXPECT_NEAR(p->y(), k.cy, 1e-9);
}

TEST(Projection, DistortionMatchesOpenCv) {
  core::Intrinsics k = defaultIntrinsics();
  k.distortion = {-0.25, 0.08, 0.0, 0.0, 0.0};
  Renderer r(Scene{}, k, CameraMount{0.5, 0.0, 0.0});
  const Eigen::Isometry3d w2c = worldToCamera({0, 0, 0}, r.mount());
  for (const Eigen::Vector3d& w : {Eigen::Vector3d(3, 1, 1.2), Eigen::Vector3d(2, -1.1, 0.1), Eigen::Vector3d(5, 0.3, 0.5)}) {
    const Eigen::Vector3d c = w2c * w;
    std::vector<cv::Point3d> obj{{c.x(), c.y(), c.z()}};
    std::vector<cv::Point2d> img;
    const cv::Matx33d km(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
    cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), km, std::vector<double>(k.distortion.begin(), k.distortion.end()), img);
    const auto p = r.project(w, {0, 0, 0});
    ASSERT_TRUE(p);
    EXPECT_NEAR(p->x(), img[0].x, 1e-6);
    EXPECT_NEAR(p->y(), img[0].y, 1e-6);
  }
}

// Sub-pixel position of a bright-to-dark step between pixels a..b of a line of samples:
// a pixel's darkness is the fraction of it the dark side covers.
double stepPosition(const std::vector<double>& v, int a, int b, double bright, double dark) {
  double covered = 0.0;
  for (int i = a; i <= b; ++i) covered += std::clamp((bright - v[static_cast<std::size_t>(i)]) / (bright - dark), 0.0, 1.0);
  return b + 0.5 - covered;
}

TEST(Rendering, VerticalEdgeLandsAtItsProjectedSubpixelPosition) {
  // The rectangle's left edge (seen from the camera) is at y = 0.2043 on the wall.
  const double y_edge = 0.2043;
  Renderer r(wallScene(-1.0, y_edge, 0.2, 1.4), defaultIntrinsics(), CameraMount{0.8, 0.0, 0.0});
  const core::Pose2 robot{0, 0, 0};
  cv::Mat img;
  r.render(robot, img);
  const auto top = r.project({3.99, y_edge, 1.2}, robot);
  const auto bottom = r.project({3.99, y_edge, 0.4}, robot);
  ASSERT_TRUE(top && bottom);
  const double expected = top->x();
  EXPECT_NEAR(bottom->x(), expected, 1e-9);
  const int centre = static_cast<int>(std::lround(expected));
  const double bright = meanOver(img, cv::Rect(centre - 30, static_cast<int>(top->y()), 15, 40));
  const double dark = meanOver(img, cv::Rect(centre + 15, static_cast<int>(top->y()), 15, 40));
  ASSERT_GT(bright - dark, 80.0);
  double sum = 0.0;
  int rows = 0;
  for (int y = static_cast<int>(top->y()) + 2; y < static_cast<int>(bottom->y()) - 2; ++y) {
    std::vector<double> v(static_cast<std::size_t>(img.cols));
    for (int x = 0; x < img.cols; ++x) v[static_cast<std::size_t>(x)] = img.at<std::uint8_t>(y, x);
    sum += stepPosition(v, centre - 3, centre + 3, bright, dark);
    ++rows;
  }
  ASSERT_GT(rows, 50);
  EXPECT_NEAR(sum / rows, expected, 0.1) << "mean edge position over " << rows << " rows";
}

TEST(Rendering, DistortedFrameHasEdgesWhereTheDistortionModelPutsThem) {
  // With barrel distortion a vertical edge off-centre bends; along it, the rendered step
  // follows the distorted projection of the edge's 3D points.
  core::Intrinsics k = defaultIntrinsics();
  k.distortion = {-0.2, 0.03, 0.0, 0.0, 0.0};
  const double y_edge = 1.2;  // well left of the image centre
  Renderer r(wallScene(-1.0, y_edge, 0.1, 1.9), k, CameraMount{1.0, 0.0, 0.0});
  const core::Pose2 robot{0, 0, 0};
  cv::Mat img;
  r.render(robot, img);
  int checked = 0;
  for (double z : {0.5, 1.0, 1.5}) {
    const auto p = r.project({3.99, y_edge, z}, robot);
    ASSERT_TRUE(p);
    const int y = static_cast<int>(std::lround(p->y()));
    const int centre = static_cast<int>(std::lround(p->x()));
    std::vector<double> v(static_cast<std::size_t>(img.cols));
    for (int x = 0; x < img.cols; ++x) v[static_cast<std::size_t>(x)] = img.at<std::uint8_t>(y, x);
    const double bright = meanOver(img, cv::Rect(centre - 14, y, 8, 1));
    const double dark = meanOver(img, cv::Rect(centre + 7, y, 8, 1));
    ASSERT_GT(bright - dark, 60.0);
    EXPECT_NEAR(stepPosition(v, centre - 4, centre + 4, bright, dark), p->x(), 0.35) << "at z = " << z;
    ++checked;
  }
  const auto top = r.project({3.99, y_edge, 1.85}, robot);
  const auto mid = r.project({3.99, y_edge, 1.0}, robot);
  EXPECT_GT(std::abs(top->x() - mid->x()), 1.0) << "the edge is visibly curved";
  EXPECT_EQ(checked, 3);
}

TEST(Rendering, ObliqueWallEdgeIsOneStraightSegment) {
  // The rectangle's top edge seen from 35 degrees off the wall normal is a slanted line.
  Renderer r(wallScene(-2.0, 1.0, 0.3, 1.5), defaultIntrinsics(), CameraMount{0.5, 0.0, 0.0});
  const core::Pose2 robot{0.5, 1.5, -0.75};
  cv::Mat img;
  r.render(robot, img);
  const auto a = r.project({3.99, 0.5, 1.5}, robot);
  const auto b = r.project({3.99, -1.5, 1.5}, robot);
  ASSERT_TRUE(a && b);
  const double slope = (b->y() - a->y()) / (b->x() - a->x());
  ASSERT_GT(std::abs(slope), 0.1) << "the edge should be slanted";
  std::vector<double> xs, ys;
  for (int x = static_cast<int>(a->x()) + 3; x < static_cast<int>(b->x()) - 3; ++x) {
    const double y_pred = a->y() + slope * (x - a->x());
    const int c = static_cast<int>(std::lround(y_pred));
    std::vector<double> col(static_cast<std::size_t>(img.rows));
    for (int y = 0; y < img.rows; ++y) col[static_cast<std::size_t>(y)] = img.at<std::uint8_t>(y, x);
    const double bright = meanOver(img, cv::Rect(x, c - 14, 1, 8));
    const double dark = meanOver(img, cv::Rect(x, c + 6, 1, 8));
    xs.push_back(x);
    ys.push_back(stepPosition(col, c - 4, c + 4, bright, dark));
  }
  ASSERT_GT(xs.size(), 60u);
  // Least-squares line through the measured edge points; every point stays within 0.3 px.
  const double n = static_cast<double>(xs.size());
  const double mx = std::accumulate(xs.begin(), xs.end(), 0.0) / n;
  const double my = std::accumulate(ys.begin(), ys.end(), 0.0) / n;
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    sxy += (xs[i] - mx) * (ys[i] - my);
    sxx += (xs[i] - mx) * (xs[i] - mx);
  }
  const double fit = sxy / sxx;
  double worst = 0.0, sq = 0.0;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const double res = ys[i] - (my + fit * (xs[i] - mx));
    worst = std::max(worst, std::abs(res));
    sq += res * res;
  }
  EXPECT_LT(worst, 0.3);
  EXPECT_LT(std::sqrt(sq / n), 0.1);
  EXPECT_NEAR(fit, slope, 0.01);
}

TEST(Rendering, BoxHidesThePosterBehindIt) {
  const core::Pose2 robot{0, 0, 0};
  const CameraMount mount{0.6, 0.0, 0.0};
  Renderer open(wallScene(-0.5, 0.5, 0.2, 1.0, false), defaultIntrinsics(), mount);
  Renderer hidden(wallScene(-0.5, 0.5, 0.2, 1.0, true), defaultIntrinsics(), mount);
  cv::Mat a, b;
  open.render(robot, a);
  hidden.render(robot, b);
  const auto centre = open.project({3.99, 0.0, 0.6}, robot);
  ASSERT_TRUE(centre);
  const int x = static_cast<int>(std::lround(centre->x()));
  const int y = static_cast<int>(std::lround(centre->y()));
  EXPECT_EQ(open.scene().patches[static_cast<std::size_t>(open.patchAt(x, y))].tag, "rect");
  const int id = hidden.patchAt(x, y);
  ASSERT_GE(id, 0);
  EXPECT_EQ(hidden.scene().patches[static_cast<std::size_t>(id)].tag, "box:b");
  EXPECT_GT(std::abs(meanOver(a, cv::Rect(x - 5, y - 5, 10, 10)) - meanOver(b, cv::Rect(x - 5, y - 5, 10, 10))), 15.0);
  // Beside the box the poster is still visible.
  const auto side = open.project({3.99, 0.47, 0.6}, robot);
  EXPECT_EQ(hidden.scene().patches[static_cast<std::size_t>(hidden.patchAt(static_cast<int>(side->x()), y))].tag, "rect");
}

TEST(Rendering, SurfacesThroughTheCameraPlaneAreClipped) {
  // A floor from 5 m behind to 5 m ahead: everything below the horizon is floor, nothing
  // above it, and no part of the floor behind the camera shows up.
  Scene s;
  RectDesc floor{{-5, -5}, {5, 5}, 0.0, "floor_tiles", 0.0};
  WorldDesc w;
  w.floors.push_back(floor);
  s = buildScene(w);
  Renderer r(s, defaultIntrinsics(), CameraMount{0.5, 0.0, 0.0});
  cv::Mat img;
  r.render({0, 0, 0}, img);
  for (int x = 0; x < img.cols; x += 16) {
    EXPECT_EQ(r.patchAt(x, 479), 0);
    EXPECT_EQ(r.patchAt(x, 300), 0);
    EXPECT_EQ(r.patchAt(x, 200), -1);
    EXPECT_EQ(r.patchAt(x, 0), -1);
  }
  // A wall 3 cm in front of the camera fills the whole view.
  Renderer close(wallScene(-1.0, 1.0, 0.2, 0.4), defaultIntrinsics(), CameraMount{0.8, 0.0, 0.0});
  close.render({3.97, 0.0, 0.0}, img);
  EXPECT_EQ(close.patchAt(0, 0), -1) << "nearer than the near plane is clipped";
  close.render({3.85, 0.0, 0.0}, img);
  for (int y = 0; y < img.rows; y += 40) {
    for (int x = 0; x < img.cols; x += 40) EXPECT_EQ(close.patchAt(x, y), 0);
  }
}

TEST(Rendering, WritesIntoTheCallersBuffer) {
  Renderer r(buildScene(loadWorld(findWorld("corridor"))), defaultIntrinsics());
  cv::Mat img(480, 640, CV_8UC1);
  const std::uint8_t* before = img.data;
  r.render({0, 0, 0}, img);
  EXPECT_EQ(img.data, before);
  EXPECT_GT(cv::mean(img)[0], 60.0);
}

}  // namespace
}  // namespace linenav::sim
