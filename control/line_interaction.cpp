// SPDX-License-Identifier: MIT
// eq. (3), (8), (10)-(12). The derivation of (8) from the point interaction matrix is short:
// a point of the image line is x = rho c - t s, y = rho s + t c; on the plane,
// 1/Z = -lambda_rho + t lambda_theta; differentiating x c + y s = rho gives
// x' c + y' s = rho' - t theta', whose constant and t terms are the two rows.
#include "linenav/control/line_interaction.hpp"

#include <stdexcept>
#include <string>

namespace linenav::control {

LineInteraction lineInteraction(double rho, double theta, double A, double B, double C, double D) {
  if (!std::isfinite(rho) || !std::isfinite(theta) || !std::isfinite(A) || !std::isfinite(B) || !std::isfinite(C) ||
      !std::isfinite(D)) {
    throw std::invalid_argument("lineInteraction: arguments must be finite");
  }
  if (D == 0.0) {
    throw std::invalid_argument(
        "lineInteraction: D = 0, the plane passes through the camera centre; use the other plane of eq. (6)");
  }
  const double c = std::cos(theta);
  const double s = std::sin(theta);
  LineInteraction out;
  out.lambda_rho = (A * rho * c + B * rho * s + C) / D;
  out.lambda_theta = (A * s - B * c) / D;
  const double lr = out.lambda_rho;
  const double lt = out.lambda_theta;
  const double r2 = 1.0 + rho * rho;
  out.L_rho << lr * c, lr * s, -lr * rho, r2 * s, -r2 * c, 0.0;
  out.L_theta << lt * c, lt * s, -lt * rho, -rho * c, -rho * s, -1.0;
  return out;
}

Vector6 cameraVelocity(double v_r, double omega_r, double delta) noexcept {
  Vector6 u;
  u << -delta * omega_r, 0.0, v_r, 0.0, -omega_r, 0.0;  // eq. (3)
  return u;
}

RobotJacobian robotJacobian(std::span<const LineOnPlane> lines, double delta) {
  if (lines.empty()) throw std::invalid_argument("robotJacobian: no lines");
  RobotJacobian J;
  for (const LineOnPlane& l : lines) {
    const LineInteraction L = lineInteraction(l.line.rho, l.line.theta, l.A, l.B, l.C, l.D);
    const double rho = l.line.rho;
    const double c = std::cos(l.line.theta);
    const double s = std::sin(l.line.theta);
    // eq. (11)
    J.J_v += L.lambda_theta * rho * rho * s - L.lambda_rho * rho * c;
    J.J_omega +=
        (1.0 + rho * rho) * c * c - rho * rho * s * s + delta * (L.lambda_theta * rho * s * c - L.lambda_rho * c * c);
  }
  const double n = static_cast<double>(lines.size());
  J.J_v /= n;
  J.J_omega /= n;
  return J;
}

double jaTerm(const ImageLine& l) noexcept {
  const double c = std::cos(l.theta);
  return c * c + l.rho * l.rho * std::cos(2.0 * l.theta);
}

double approximateJa(std::span<const ImageLine> lines) noexcept {
  if (lines.empty()) return 0.0;
  double sum = 0.0;
  for (const ImageLine& l : lines) sum += jaTerm(l);
  return sum / static_cast<double>(lines.size());
}

}  // namespace linenav::control
