// SPDX-License-Identifier: MIT
// eq. (8) against finite differences: random 3D lines, random planes through them, random
// camera velocity screws; the camera is moved by +-dt, the line reprojected, and the central
// differences of (rho, theta) compared with L_rho . u_c and L_theta . u_c. Then the robot
// Jacobians of eq. (3), (10)-(11) against a unicycle driven along an exact arc, and eq. (12)
// against eq. (11).
#include "linenav/control/line_interaction.hpp"

#include <gtest/gtest.h>

#include <random>
#include <stdexcept>
#include <vector>

#include "linenav/drivers/sim/kinematics.hpp"
#include "projection.hpp"

namespace linenav::control {
namespace {

using testing::CameraPose;
using testing::Line3;
using testing::planeThrough;
using testing::project;
using testing::robotCamera;
using testing::toCamera;

// A point fixed in the scene, seen from a camera that moved for dt with the screw (v, omega)
// expressed in its own frame: the new frame is rotated by exp(dt [omega]) and translated by
// dt v. Central differences cancel the second-order difference to the exact screw motion.
Line3 afterCameraMotion(const Line3& l, const Eigen::Vector3d& v, const Eigen::Vector3d& omega, double dt) {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  if (omega.norm() > 0.0) R = Eigen::AngleAxisd(omega.norm() * dt, omega.normalized()).toRotationMatrix();
  return {R.transpose() * (l.P0 - v * dt), R.transpose() * l.d};
}

struct RandomScene {
  std::mt19937 rng{20160501};
  std::uniform_real_distribution<double> unit{-1.0, 1.0};

  Eigen::Vector3d vec() { return {unit(rng), unit(rng), unit(rng)}; }
  Line3 line() {
    std::uniform_real_distribution<double> depth(1.0, 10.0);
    const Eigen::Vector3d P0(2.0 * unit(rng), 2.0 * unit(rng), depth(rng));
    return {P0, vec().normalized()};
  }
};

TEST(LineInteraction, MatchesFiniteDifferencesOfReprojectedLines) {
  RandomScene scene;
  constexpr double dt = 1e-6;
  int checked = 0;
  double worst_rho = 0.0;
  double worst_theta = 0.0;
  while (checked < 500) {
    const Line3 l = scene.line();
    const auto image = project(l);
    if (!image || std::abs(image->rho) > 3.0) continue;  // through the centre, or far off any image
    const LineOnPlane plane = planeThrough(l, *image, scene.vec());
    if (std::abs(plane.D) < 0.2) continue;  // plane (nearly) through the camera centre
    const Eigen::Vector3d v = scene.vec();
    const Eigen::Vector3d omega = scene.vec();
    Vector6 u_c;
    u_c << v, omega;

    const auto plus = project(afterCameraMotion(l, v, omega, dt), image->theta);
    const auto minus = project(afterCameraMotion(l, v, omega, -dt), image->theta);
    ASSERT_TRUE(plus && minus);
    const double rho_dot = (plus->rho - minus->rho) / (2.0 * dt);
    const double theta_dot = core::wrapAngle(plus->theta - minus->theta) / (2.0 * dt);

    const LineInteraction L = lineInteraction(image->rho, image->theta, plane.A, plane.B, plane.C, plane.D);
    const double scale =
        1.0 + u_c.norm() * (1.0 + std::abs(L.lambda_rho) + std::abs(L.lambda_theta)) * (1.0 + image->rho * image->rho);
    EXPECT_NEAR(L.L_rho.dot(u_c), rho_dot, 1e-6 * scale) << "line " << checked;
    EXPECT_NEAR(L.L_theta.dot(u_c), theta_dot, 1e-6 * scale) << "line " << checked;
    worst_rho = std::max(worst_rho, std::abs(L.L_rho.dot(u_c) - rho_dot) / scale);
    worst_theta = std::max(worst_theta, std::abs(L.L_theta.dot(u_c) - theta_dot) / scale);
    ++checked;
  }
  RecordProperty("worst_rho_error", std::to_string(worst_rho));
  RecordProperty("worst_theta_error", std::to_string(worst_theta));
}

// The opposite convention (the screw of the scene relative to the camera) would flip the
// sign of every column; this pins ours down on one hand-checkable case: a camera moving right
// (+x) sees a vertical line at x = 0.2 (rho = 0.2, theta = 0, 2 m away) move left.
TEST(LineInteraction, CameraMovingRightMovesAVerticalLineLeft) {
  // The line X = 0.4 m, Z = 2 m lies on the plane z - 2 = 0 (A = B = 0, C = 1, D = -2).
  const LineInteraction L = lineInteraction(0.2, 0.0, 0.0, 0.0, 1.0, -2.0);
  EXPECT_DOUBLE_EQ(L.lambda_rho, -0.5);  // -1/Z
  EXPECT_DOUBLE_EQ(L.lambda_theta, 0.0);
  Vector6 u_c = Vector6::Zero();
  u_c(0) = 1.0;                              // 1 m/s to the right
  EXPECT_DOUBLE_EQ(L.L_rho.dot(u_c), -0.5);  // x = X/Z moves by -v/Z
  u_c.setZero();
  u_c(4) = 1.0;  // pan right about +y (y points down): the scene moves left
  EXPECT_DOUBLE_EQ(L.L_rho.dot(u_c), -(1.0 + 0.04));
}

TEST(LineInteraction, AnyPlaneThroughTheLineGivesTheSameMatrix) {
  RandomScene scene;
  int checked = 0;
  while (checked < 200) {
    const Line3 l = scene.line();
    const auto image = project(l);
    if (!image) continue;
    const LineOnPlane p1 = planeThrough(l, *image, scene.vec());
    const LineOnPlane p2 = planeThrough(l, *image, scene.vec());
    if (std::abs(p1.D) < 0.2 || std::abs(p2.D) < 0.2) continue;
    const LineInteraction L1 = lineInteraction(image->rho, image->theta, p1.A, p1.B, p1.C, p1.D);
    const LineInteraction L2 = lineInteraction(image->rho, image->theta, p2.A, p2.B, p2.C, p2.D);
    EXPECT_LT((L1.L_rho - L2.L_rho).norm(), 1e-8 * (1.0 + L1.L_rho.norm())) << "line " << checked;
    EXPECT_LT((L1.L_theta - L2.L_theta).norm(), 1e-8 * (1.0 + L1.L_theta.norm())) << "line " << checked;
    ++checked;
  }
}

TEST(LineInteraction, RejectsAPlaneThroughTheCameraCentre) {
  EXPECT_THROW((void)lineInteraction(0.1, 0.2, 0.0, 1.0, 0.0, 0.0), std::invalid_argument);
  EXPECT_THROW((void)lineInteraction(std::nan(""), 0.2, 0.0, 1.0, 0.0, 1.0), std::invalid_argument);
}

TEST(LineInteraction, CameraVelocityOfTheUnicycleIsEquation3) {
  const Vector6 u = cameraVelocity(0.2, 0.5, 0.13);
  Vector6 expected;
  expected << -0.13 * 0.5, 0.0, 0.2, 0.0, -0.5, 0.0;
  EXPECT_EQ(u, expected);
}

// A corridor-like scene of world lines: verticals on both walls, floor/wall edges along the
// path, and horizontals across it.
std::vector<Line3> corridorLines() {
  std::vector<Line3> lines;
  for (double x = 4.0; x <= 10.0; x += 1.5) {
    lines.push_back({{x, 1.0, 0.0}, {0.0, 0.0, 1.0}});
    lines.push_back({{x + 0.7, -1.0, 0.0}, {0.0, 0.0, 1.0}});
  }
  lines.push_back({{0.0, 1.0, 0.0}, {1.0, 0.0, 0.0}});
  lines.push_back({{0.0, -1.0, 2.5}, {1.0, 0.0, 0.0}});
  lines.push_back({{12.0, 0.0, 1.0}, {0.0, 1.0, 0.0}});
  lines.push_back({{12.0, 0.0, 2.2}, {0.0, 1.0, 0.3}});
  return lines;
}

// X_a (eq. 9) of the lines seen from a robot pose.
double centroid(const std::vector<Line3>& world, const core::Pose2& robot, double delta, double height) {
  const CameraPose cam = robotCamera(robot, delta, height);
  double sum = 0.0;
  for (const Line3& l : world) sum += footAbscissa(*project(toCamera(cam, l)));
  return sum / static_cast<double>(world.size());
}

// eq. (10)-(11) with eq. (3): the centroid's rate when the robot drives (v_r, omega_r) along
// an exact arc, the camera delta ahead of the rotation centre. This checks eq. (3) and (11)
// on geometry built independently of them.
TEST(RobotJacobian, MatchesTheCentroidRateOfADrivenUnicycle) {
  const std::vector<Line3> world = corridorLines();
  constexpr double delta = 0.13;
  constexpr double height = 0.4;
  constexpr double dt = 1e-6;
  const core::Pose2 poses[] = {{0.0, 0.0, 0.0}, {0.5, 0.3, 0.15}, {1.0, -0.4, -0.2}, {2.0, 0.1, 0.05}};
  const std::pair<double, double> speeds[] = {{0.15, 0.0}, {0.0, 0.4}, {0.2, -0.3}};
  for (const core::Pose2& pose : poses) {
    const CameraPose cam = robotCamera(pose, delta, height);
    std::vector<LineOnPlane> planes;
    for (const Line3& l : world) {
      const Line3 c = toCamera(cam, l);
      planes.push_back(planeThrough(c, *project(c), Eigen::Vector3d(0.3, 1.0, -0.2)));
    }
    const RobotJacobian J = robotJacobian(planes, delta);
    for (const auto& [v, omega] : speeds) {
      const double X_plus = centroid(world, sim::integrateArc(pose, v, omega, dt), delta, height);
      const double X_minus = centroid(world, sim::integrateArc(pose, -v, -omega, dt), delta, height);
      const double X_dot = (X_plus - X_minus) / (2.0 * dt);
      EXPECT_NEAR(J.J_v * v + J.J_omega * omega, X_dot, 1e-6)
          << "pose (" << pose.x << ", " << pose.y << ", " << pose.theta << ") v " << v << " omega " << omega;
    }
  }
}

// eq. (12) is eq. (11) with delta = 0, exactly, for any lines; this also fixes the sign of its
// rho^2 term, which the paper prints as "- rho^2 cos(2 theta)".
TEST(RobotJacobian, JaIsJomegaWithoutDelta) {
  RandomScene scene;
  std::vector<LineOnPlane> planes;
  std::vector<ImageLine> lines;
  while (planes.size() < 50) {
    const Line3 l = scene.line();
    const auto image = project(l);
    if (!image) continue;
    const LineOnPlane p = planeThrough(l, *image, scene.vec());
    if (std::abs(p.D) < 0.2) continue;
    planes.push_back(p);
    lines.push_back(*image);
  }
  for (std::size_t n = 1; n <= planes.size(); n += 7) {
    const RobotJacobian J = robotJacobian(std::span(planes).first(n), 0.0);
    EXPECT_NEAR(approximateJa(std::span(lines).first(n)), J.J_omega, 1e-12 * (1.0 + std::abs(J.J_omega)));
  }
}

// Near the image centre, lines a few metres away, delta = 0.13 m: J_a within 5 % of the full
// J_omega, and J_v near 0 (the approximation of eq. 12). For a vertical line at depth Z,
// J_omega - J_a = delta / Z, i.e. 4.3 % at Z = 3 m.
TEST(RobotJacobian, JaApproximatesJomegaNearTheImageCentre) {
  constexpr double delta = 0.13;
  std::vector<LineOnPlane> planes;
  std::vector<ImageLine> lines;
  for (double X = -0.3; X <= 0.3; X += 0.1) {
    for (double Z : {3.0, 4.5, 6.0}) {
      const Line3 l{{X, 0.0, Z}, {0.0, 1.0, 0.0}};
      const ImageLine image = *project(l);
      ASSERT_LE(std::abs(image.rho), 0.1);
      planes.push_back(planeThrough(l, image, Eigen::Vector3d(1.0, 0.0, 0.2)));
      lines.push_back(image);
    }
  }
  const RobotJacobian J = robotJacobian(planes, delta);
  const double J_a = approximateJa(lines);
  EXPECT_GT(J_a, 1.0);
  EXPECT_LT(std::abs(J.J_omega - J_a) / J.J_omega, 0.05);
  EXPECT_LT(std::abs(J.J_v), 0.02);

  // Far from the centre (rho = 0.6) and close (Z = 1 m) the approximation degrades, which is
  // what the paper's "centroid near the image centre" assumption is about.
  const Line3 far_line{{0.6, 0.0, 1.0}, {0.0, 1.0, 0.0}};
  const ImageLine far_image = *project(far_line);
  const LineOnPlane far_plane = planeThrough(far_line, far_image, Eigen::Vector3d(1.0, 0.0, 0.2));
  const RobotJacobian J_far = robotJacobian(std::span(&far_plane, 1), delta);
  EXPECT_GT(std::abs(J_far.J_omega - jaTerm(far_image)) / J_far.J_omega, 0.05);
  EXPECT_GT(std::abs(J_far.J_v), 0.3);
}

}  // namespace
}  // namespace linenav::control
