// SPDX-License-Identifier: MIT
// The interaction matrix of an image line (eq. 8) and the robot Jacobians built on it
// (eq. 3, 10-12).
//
// Conventions (checked by tests/unit/control/line_interaction_test.cpp against finite
// differences of reprojected 3D lines):
// - Camera frame as OpenCV: x right, y down, z forward (optical axis). Image coordinates are
//   normalized (x = X/Z, y = Y/Z); an image line is x cos(theta) + y sin(theta) - rho = 0.
// - u_c = (v_x, v_y, v_z, omega_x, omega_y, omega_z) is the velocity screw of the camera
//   itself, expressed in its own frame (ViSP's convention): a static scene point P, in camera
//   coordinates, moves as dP/dt = -v - omega x P. Then d(rho)/dt = L_rho . u_c and
//   d(theta)/dt = L_theta . u_c.
// - The robot is a unicycle whose yaw rate omega_r is positive counter-clockwise seen from
//   above (turning left), with the camera delta metres ahead of the rotation centre and its
//   optical axis horizontal and along the robot's heading; then eq. (3) holds:
//   u_c = (-delta omega_r, 0, v_r, 0, -omega_r, 0).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <span>

namespace linenav::control {

using Vector6 = Eigen::Matrix<double, 6, 1>;

// An image line in normalized coordinates: x cos(theta) + y sin(theta) - rho = 0.
struct ImageLine {
  double rho = 0.0;
  double theta = 0.0;  // rad
};

// An image line together with a plane A x + B y + C z + D = 0 (camera frame, metres) that
// contains its 3D line and does not pass through the camera centre (D != 0). Any such
// plane gives the same interaction matrix.
struct LineOnPlane {
  ImageLine line;
  double A = 0.0;
  double B = 0.0;
  double C = 0.0;
  double D = 0.0;
};

struct LineInteraction {
  Vector6 L_rho;
  Vector6 L_theta;
  double lambda_rho = 0.0;
  double lambda_theta = 0.0;
};

// eq. (8). Throws std::invalid_argument when D is zero or an argument is not finite.
[[nodiscard]] LineInteraction lineInteraction(double rho, double theta, double A, double B, double C, double D);

// eq. (3): the camera velocity screw produced by the robot's (v_r, omega_r).
[[nodiscard]] Vector6 cameraVelocity(double v_r, double omega_r, double delta) noexcept;

// X = rho cos(theta): abscissa of the foot of the normal from the image origin (eq. 9).
[[nodiscard]] inline double footAbscissa(const ImageLine& l) noexcept {
  return l.rho * std::cos(l.theta);
}

// eq. (10)-(11): d(X_a)/dt = J_v v_r + J_omega omega_r for the centroid X_a of the lines.
struct RobotJacobian {
  double J_v = 0.0;
  double J_omega = 0.0;
};
// Throws std::invalid_argument for an empty set or a plane with D = 0.
[[nodiscard]] RobotJacobian robotJacobian(std::span<const LineOnPlane> lines, double delta);

// eq. (12): J_omega with delta neglected, which needs no 3D information:
//   J_a = (1/n) sum (cos^2 theta_i + rho_i^2 cos(2 theta_i)).
// The paper prints "- rho^2 cos(2 theta)"; setting delta = 0 in eq. (11) gives
// (1 + rho^2) cos^2 - rho^2 sin^2 = cos^2 + rho^2 cos(2 theta), which is what the finite
// difference tests confirm, and what makes J_a > 1 for the vertical lines that dominate a
// corridor, as the paper's Discussion reports. Returns 0 for an empty set.
[[nodiscard]] double approximateJa(std::span<const ImageLine> lines) noexcept;

// Per-line term of eq. (12).
[[nodiscard]] double jaTerm(const ImageLine& l) noexcept;

}  // namespace linenav::control
