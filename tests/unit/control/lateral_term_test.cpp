// SPDX-License-Identifier: MIT
// The lateral term of IbvsLaw (control/ibvs_law.hpp) on projected 3D lines of a corridor:
// its sign, its size against eq. (8)'s d theta / d v_x = cos^2 theta / h, its invariance to
// forward motion along the path, its small response to a heading error, and that a zero
// gain or too few usable lines leave eq. (14) exactly as the paper has it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "linenav/control/ibvs_law.hpp"
#include "paper_law.hpp"
#include "projection.hpp"

namespace linenav::control {
namespace {

using testing::CameraPose;
using testing::Line3;

constexpr double kDelta = 0.13;
constexpr double kHeight = 0.5;

struct View {
  std::vector<ImageLine> lines;
  std::vector<double> y_mid;  // normalized image y of each line's point 4 m ahead of the key pose
};

// A 2 m wide corridor along world x: floor-wall edges, skirting tops, dado rails and
// ceiling-wall edges along the path on both sides, plus door jambs (vertical lines) ahead.
std::vector<Line3> corridor() {
  std::vector<Line3> w;
  for (double side : {-1.0, 1.0}) {
    for (double z : {0.0, 0.1, 0.95, 2.6}) w.push_back({{0.0, side, z}, {1.0, 0.0, 0.0}});
    for (double x : {3.0, 4.5, 6.0, 8.0}) w.push_back({{x, side, 0.0}, {0.0, 0.0, 1.0}});
  }
  return w;
}

View look(const std::vector<Line3>& world, const core::Pose2& robot, const std::vector<ImageLine>* ref = nullptr) {
  const CameraPose cam = testing::robotCamera(robot, kDelta, kHeight);
  View v;
  for (std::size_t i = 0; i < world.size(); ++i) {
    const Line3 c = testing::toCamera(cam, world[i]);
    const double theta_ref = ref ? (*ref)[i].theta : 0.0;
    const auto l = testing::project(c, theta_ref);
    EXPECT_TRUE(l.has_value());
    v.lines.push_back(*l);
    // A point of the line well in front of the camera (4 m ahead along the path, or the
    // jamb at half the camera height).
    const Eigen::Vector3d P = world[i].d.z() != 0.0 ? Eigen::Vector3d(world[i].P0.x(), world[i].P0.y(), 0.25)
                                                    : Eigen::Vector3d(4.0, world[i].P0.y(), world[i].P0.z());
    const Eigen::Vector3d Pc = cam.R.transpose() * (P - cam.centre);
    v.y_mid.push_back(Pc.y() / Pc.z());
  }
  return v;
}

IbvsParams withGain(double gain) {
  IbvsParams p = paperLaw();
  p.lambda = 1.5;
  p.lateral_gain = gain;
  return p;
}

// Key image on the path at x = 0; I_NN 1 m further.
struct Scene {
  std::vector<Line3> world = corridor();
  View N = look(world, {0.0, 0.0, 0.0});
  View NN = look(world, {1.0, 0.0, 0.0}, &N.lines);
};

TEST(IbvsLateralTerm, OffsetToTheLeftGivesPositiveErrorAndTurnsRight) {
  const Scene s;
  const double y = 0.10;
  const View a = look(s.world, {-0.5, y, 0.0}, &s.N.lines);
  IbvsLaw paper(withGain(0.0));
  IbvsLaw law(withGain(4.0));
  const IbvsResult r0 = paper.compute(a.lines, s.N.lines, s.NN.lines, s.N.y_mid);
  const IbvsResult r = law.compute(a.lines, s.N.lines, s.NN.lines, s.N.y_mid);
  ASSERT_EQ(r.status, IbvsStatus::ok);
  // The eight edges along the path are the usable lines; the jambs are vertical.
  EXPECT_EQ(r.lateral_lines, 8u);
  // eq. (8): d theta / d v_x = cos^2 theta / h for a line at height h below the camera, and
  // the camera moved by -y along its x axis. The median of the eight values.
  std::vector<double> expected;
  for (const Line3& l : s.world) {
    if (l.d.x() == 0.0) continue;
    const double h = kHeight - l.P0.z();  // below the camera, camera y down
    const double d = -l.P0.y();           // camera x right; world y left
    const double cos2 = h * h / (h * h + d * d);
    expected.push_back(cos2 / std::abs(h) * y);
  }
  std::sort(expected.begin(), expected.end());
  const double median = 0.5 * (expected[3] + expected[4]);
  EXPECT_GT(r.e_lat, 0.0);
  EXPECT_NEAR(r.e_lat, median, 0.3 * median);
  EXPECT_NEAR(r.omega, r0.omega - 4.0 * r.e_lat, 1e-12);
  EXPECT_LT(r.omega, r0.omega);  // the term turns the robot right, back towards the path
  // The centroid alone barely sees the offset: the term is what steers back.
  EXPECT_GT(std::abs(r.omega - r0.omega), 3.0 * std::abs(r0.omega));
}

TEST(IbvsLateralTerm, OffsetToTheRightTurnsLeft) {
  const Scene s;
  const View a = look(s.world, {-0.5, -0.08, 0.0}, &s.N.lines);
  IbvsLaw law(withGain(4.0));
  const IbvsResult r = law.compute(a.lines, s.N.lines, s.NN.lines, s.N.y_mid);
  EXPECT_EQ(r.lateral_lines, 8u);
  EXPECT_LT(r.e_lat, 0.0);
  EXPECT_GT(r.omega, 0.0);
}

TEST(IbvsLateralTerm, ForwardMotionOnThePathGivesNoLateralError) {
  const Scene s;
  for (double behind : {0.3, 0.8, 1.5}) {
    const View a = look(s.world, {-behind, 0.0, 0.0}, &s.N.lines);
    IbvsLaw law(withGain(4.0));
    const IbvsResult r = law.compute(a.lines, s.N.lines, s.NN.lines, s.N.y_mid);
    EXPECT_EQ(r.lateral_lines, 8u);
    EXPECT_NEAR(r.e_lat, 0.0, 1e-9) << behind << " m behind I_N";
  }
}

TEST(IbvsLateralTerm, AHeadingErrorMovesItFarLessThanAnOffset) {
  const Scene s;
  IbvsLaw law(withGain(4.0));
  const View turned = look(s.world, {-0.5, 0.0, 2.0 * std::numbers::pi / 180.0}, &s.N.lines);
  const View offset = look(s.world, {-0.5, 0.05, 0.0}, &s.N.lines);
  const IbvsResult rt = law.compute(turned.lines, s.N.lines, s.NN.lines, s.N.y_mid);
  const IbvsResult ro = law.compute(offset.lines, s.N.lines, s.NN.lines, s.N.y_mid);
  ASSERT_GT(rt.lateral_lines, 0u);
  ASSERT_GT(ro.lateral_lines, 0u);
  // 2 deg of heading moves e_lat by less than a fifth of what 5 cm of offset does.
  EXPECT_LT(std::abs(rt.e_lat), 0.2 * std::abs(ro.e_lat));
}

TEST(IbvsLateralTerm, ZeroGainOrNoMidpointsIsThePapersLaw) {
  const Scene s;
  const View a = look(s.world, {-0.5, 0.1, 0.03}, &s.N.lines);
  IbvsLaw paper(withGain(0.0));
  IbvsLaw law(withGain(4.0));
  const IbvsResult r_paper = paper.compute(a.lines, s.N.lines, s.NN.lines, s.N.y_mid);
  const IbvsResult r_plain = law.compute(a.lines, s.N.lines, s.NN.lines);
  const IbvsResult r_three = paper.compute(a.lines, s.N.lines, s.NN.lines);
  EXPECT_EQ(r_paper.lateral_lines, 0u);
  EXPECT_EQ(r_plain.lateral_lines, 0u);
  EXPECT_EQ(r_paper.omega, r_three.omega);
  EXPECT_EQ(r_plain.omega, r_three.omega);
}

TEST(IbvsLateralTerm, TooFewUsableLinesLeaveTheTermOut) {
  // Only the vertical jambs and two edges along the path: fewer than min_lines = 3.
  std::vector<Line3> world;
  int edges = 0;
  for (const Line3& l : corridor()) {
    if (l.d.x() == 0.0) {
      world.push_back(l);
    } else if (edges < 2) {
      world.push_back(l);
      ++edges;
    }
  }
  const View N = look(world, {0.0, 0.0, 0.0});
  const View a = look(world, {-0.5, 0.1, 0.0}, &N.lines);
  IbvsLaw law(withGain(4.0));
  IbvsLaw paper(withGain(0.0));
  const IbvsResult r = law.compute(a.lines, N.lines, {}, N.y_mid);
  EXPECT_EQ(r.lateral_lines, 0u);
  EXPECT_EQ(r.omega, paper.compute(a.lines, N.lines, {}).omega);
}

TEST(IbvsLateralTerm, NegativeGainIsRefused) {
  IbvsParams p = paperLaw();
  p.lateral_gain = -1.0;
  EXPECT_THROW(IbvsLaw{p}, std::invalid_argument);
}

}  // namespace
}  // namespace linenav::control
