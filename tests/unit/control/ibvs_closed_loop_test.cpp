// SPDX-License-Identifier: MIT
// IbvsLaw closing the loop on a simulated unicycle: a camera delta = 0.13 m ahead of the
// rotation centre, 0.4 m high, looks down a corridor (vertical door frames on both walls,
// wall/floor and wall/ceiling edges, horizontals on the end wall). I_N and I_NN are the
// images from the taught poses (3, 0, 0) and (4, 0, 0) on the taught path y = 0. The robot
// starts at the origin with a heading error, drives at constant v = 0.15 m/s, and applies
// omega from eq. (14) at 6 Hz (zero-order hold, exact arcs) until it is 0.5 m short of I_N.
//
// The bound on the final error, from the model the law is built on: with
// e = h1 (X_a - X_N) + h2 (X_a - X_NN), de/dt = J_omega omega + J_v v (eq. 4, 11) and
// omega = -lambda e / J_a, so e decays at a rate of at least lambda k (k = min J_omega / J_a
// over the run) towards the bias J_v v / (lambda k) left by neglecting J_v. Hence
//   |e(T)| <= |e(0)| exp(-lambda k T) + max|J_v| v / (lambda k).
// J_v and J_omega are measured along the run from the true 3D lines (eq. 11); the test
// asserts the final error is below this bound with a factor 1.5 on the bias (J varies over
// the run) and below 5 % of the initial error.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "linenav/control/ibvs_law.hpp"
#include "linenav/control/line_interaction.hpp"
#include "linenav/drivers/sim/kinematics.hpp"
#include "paper_law.hpp"
#include "projection.hpp"

namespace linenav::control {
namespace {

using testing::CameraPose;
using testing::Line3;
using testing::planeThrough;
using testing::project;
using testing::robotCamera;
using testing::toCamera;

constexpr double kDelta = 0.13;
constexpr double kHeight = 0.4;
constexpr double kHalfWidth = 0.64;  // normalized half image: 320 px / fx = 500 px
constexpr double kHalfHeight = 0.48;

struct Segment {
  Eigen::Vector3d a;
  Eigen::Vector3d b;
};

std::vector<Segment> corridor() {
  std::vector<Segment> s;
  for (double x = 6.0; x <= 14.0; x += 1.5) {
    s.push_back({{x, 1.0, 0.0}, {x, 1.0, 2.2}});
    s.push_back({{x + 0.6, -1.0, 0.0}, {x + 0.6, -1.0, 2.2}});
  }
  s.push_back({{4.0, 1.0, 0.0}, {16.0, 1.0, 0.0}});
  s.push_back({{4.0, -1.0, 0.0}, {16.0, -1.0, 0.0}});
  s.push_back({{4.0, 1.0, 2.5}, {16.0, 1.0, 2.5}});
  s.push_back({{4.0, -1.0, 2.5}, {16.0, -1.0, 2.5}});
  s.push_back({{16.0, -1.0, 1.0}, {16.0, 1.0, 1.0}});
  s.push_back({{16.0, -0.8, 2.0}, {16.0, 0.8, 2.0}});
  return s;
}

struct View {
  std::vector<ImageLine> lines;
  std::vector<LineOnPlane> planes;  // the same lines with a plane through each (for eq. 11)
  std::vector<bool> visible;
};

// What the camera of a robot at `pose` sees: a segment is visible when its midpoint is in
// front of the camera and inside the image.
View look(const std::vector<Segment>& world, const core::Pose2& pose) {
  const CameraPose cam = robotCamera(pose, kDelta, kHeight);
  View v;
  for (const Segment& s : world) {
    const Line3 l = toCamera(cam, {s.a, s.b - s.a});
    const Eigen::Vector3d mid = cam.R.transpose() * (0.5 * (s.a + s.b) - cam.centre);
    const auto image = project(l);
    const bool in =
        image && mid.z() > 0.5 && std::abs(mid.x() / mid.z()) < kHalfWidth && std::abs(mid.y() / mid.z()) < kHalfHeight;
    v.visible.push_back(in);
    v.lines.push_back(image.value_or(ImageLine{}));
    v.planes.push_back(planeThrough(l, v.lines.back(), Eigen::Vector3d(0.37, 0.81, -0.45)));
  }
  return v;
}

struct LoopRun {
  double e0 = 0.0;
  double e_final = 0.0;
  double max_abs_e = 0.0;
  double first_omega = 0.0;
  double max_J_v = 0.0;
  double min_k = 1e9;  // J_omega / J_a
  double T = 0.0;
  core::Pose2 final_pose;
  std::size_t min_lines = 1000;
  std::size_t max_lines = 0;
  bool all_ok = true;
};

// omega_sign = -1 applies the law with the wrong sign, to show the test can tell.
LoopRun drive(double heading0, double lateral0, double omega_sign = 1.0) {
  const std::vector<Segment> world = corridor();
  const View N = look(world, {3.0, 0.0, 0.0});
  const View NN = look(world, {4.0, 0.0, 0.0});
  IbvsLaw law(paperLaw());  // lambda 0.5, h1 0.6, h2 0.4
  constexpr double v = 0.15;
  constexpr double dt = 1.0 / 6.0;
  core::Pose2 pose{0.0, lateral0, heading0};
  LoopRun run;
  std::vector<ImageLine> a_m;
  std::vector<ImageLine> N_m;
  std::vector<ImageLine> NN_m;
  std::vector<LineOnPlane> planes_m;
  for (int k = 0; pose.x < 2.5 && k < 1000; ++k) {
    const View a = look(world, pose);
    a_m.clear();
    N_m.clear();
    NN_m.clear();
    planes_m.clear();
    for (std::size_t i = 0; i < world.size(); ++i) {
      if (a.visible[i] && N.visible[i] && NN.visible[i]) {
        a_m.push_back(a.lines[i]);
        N_m.push_back(N.lines[i]);
        NN_m.push_back(NN.lines[i]);
        planes_m.push_back(a.planes[i]);
      }
    }
    const IbvsResult r = law.compute(a_m, N_m, NN_m);
    run.all_ok = run.all_ok && r.status == IbvsStatus::ok;
    if (!r.usable()) break;
    const RobotJacobian J = robotJacobian(planes_m, kDelta);
    run.max_J_v = std::max(run.max_J_v, std::abs(J.J_v));
    run.min_k = std::min(run.min_k, J.J_omega / r.J_a);
    run.min_lines = std::min(run.min_lines, a_m.size());
    run.max_lines = std::max(run.max_lines, a_m.size());
    if (k == 0) {
      run.e0 = r.error;
      run.first_omega = r.omega;
    }
    run.e_final = r.error;
    run.max_abs_e = std::max(run.max_abs_e, std::abs(r.error));
    pose = sim::integrateArc(pose, v, omega_sign * r.omega, dt);
    run.T = (k + 1) * dt;
  }
  run.final_pose = pose;
  return run;
}

double bound(const LoopRun& r) {
  const double lambda = paperLaw().lambda;
  return std::abs(r.e0) * std::exp(-lambda * r.min_k * r.T) + 1.5 * r.max_J_v * 0.15 / (lambda * r.min_k);
}

class ClosedLoopHeading : public ::testing::TestWithParam<double> {};

TEST_P(ClosedLoopHeading, HeadingErrorConvergesAtConstantSpeed) {
  const double heading0 = GetParam();
  const LoopRun r = drive(heading0, 0.0);
  ASSERT_TRUE(r.all_ok);
  EXPECT_EQ(r.min_lines, r.max_lines) << "the same lines stay in view over the run";
  EXPECT_GE(r.min_lines, 10u);
  EXPECT_GT(r.T, 15.0);
  // Heading left (> 0) shifts the scene right in the image: X_a > X_N, and the first command
  // turns right.
  EXPECT_GT(r.e0 * heading0, 0.0);
  EXPECT_LT(r.first_omega * heading0, 0.0);
  EXPECT_GT(r.min_k, 0.9);
  const double b = bound(r);
  EXPECT_LT(std::abs(r.e_final), b) << "e0 " << r.e0 << " J_v max " << r.max_J_v << " k " << r.min_k;
  EXPECT_LT(std::abs(r.e_final), 0.05 * std::abs(r.e0));
  // The heading ends near the taught one (the remaining heading makes up for the lateral
  // offset picked up while turning back).
  EXPECT_LT(std::abs(r.final_pose.theta), 0.25 * std::abs(heading0));
  RecordProperty("e0", std::to_string(r.e0));
  RecordProperty("e_final", std::to_string(r.e_final));
  RecordProperty("bound", std::to_string(b));
  RecordProperty("final_heading_deg", std::to_string(r.final_pose.theta * 180.0 / std::numbers::pi));
  RecordProperty("final_lateral_m", std::to_string(r.final_pose.y));
}

INSTANTIATE_TEST_SUITE_P(Headings, ClosedLoopHeading,
                         ::testing::Values(8.0 * std::numbers::pi / 180.0, -8.0 * std::numbers::pi / 180.0,
                                           15.0 * std::numbers::pi / 180.0));

TEST(ClosedLoopSign, TheWrongSignOfOmegaDiverges) {
  const double heading0 = 8.0 * std::numbers::pi / 180.0;
  const LoopRun r = drive(heading0, 0.0, -1.0);
  EXPECT_GT(r.max_abs_e, 3.0 * std::abs(r.e0));
}

TEST(ClosedLoop, LateralAndHeadingOffsetConverges) {
  const LoopRun r = drive(8.0 * std::numbers::pi / 180.0, 0.25);
  ASSERT_TRUE(r.all_ok);
  EXPECT_LT(std::abs(r.e_final), bound(r));
  EXPECT_LT(std::abs(r.e_final), 0.05 * std::abs(r.e0));
}

}  // namespace
}  // namespace linenav::control
