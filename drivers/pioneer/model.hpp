// SPDX-License-Identifier: MIT
// Robot model parameters and the one place where SI units meet ARCOS units.
//
// The controller names itself in its SYNC2 reply (name, class, subclass); the subclass
// selects the conversion factors, with the Pioneer 3-DX (SH controller) as the default.
// ARCOS units: distance mm * DistConvFactor, heading 4096 units per turn
// (AngleConvFactor 0.001534 rad), wheel speed mm/s * VelConvFactor, VEL2 in steps of
// Vel2Divisor mm/s, rotation from the wheel-speed difference with DiffConvFactor.
#pragma once

#include <cstdint>
#include <numbers>
#include <string>
#include <string_view>
#include <vector>

namespace linenav::pioneer {

// One sonar transducer in the robot frame (x forward, y left, origin at the rotation
// centre): its position (m) and the direction of its beam axis (rad, 0 = straight ahead).
struct SonarTransducer {
  double x = 0.0;
  double y = 0.0;
  double heading = 0.0;
};

// The Pioneer 3-DX's two rings of eight (ARIA's p3dx-sh parameters, SonarUnit): 0..7 the
// front array from left (+90 deg) to right (-90 deg), 8..15 the rear array from right to
// left. ARCOS numbers the readings in the SIP the same way.
[[nodiscard]] std::vector<SonarTransducer> p3dxSonarRing();

struct ModelParams {
  std::string subclass = "p3dx-sh";
  bool known = true;                  // false: an unknown subclass, defaults used
  double dist_conv_mm = 1.0;          // mm per position unit (0.485 on the old P3-DX)
  double angle_conv_rad = 2.0 * std::numbers::pi / 4096.0;  // 0.001534 rad per unit
  double vel_conv_mm_s = 1.0;         // mm/s per wheel-speed unit
  double vel2_divisor_mm_s = 20.0;    // mm/s per VEL2 step
  double diff_conv = 0.0056;          // rad/s per (mm/s) of half the wheel-speed difference
  double range_conv_mm = 1.0;         // mm per sonar range unit
  double max_v = 2.2;                 // m/s, ARCOS absolute limit
  double max_omega = 500.0 * std::numbers::pi / 180.0;  // rad/s
  int sonar_count = 16;
  std::vector<SonarTransducer> sonar = p3dxSonarRing();     // per sonar index; size() == sonar_count
  double sonar_cone_rad = 30.0 * std::numbers::pi / 180.0;  // full beam width
  double sonar_max_range_m = 5.0;                           // a reading at or beyond this is "no echo"
  int sonar_front_count = 8;                                // indices [0, sonar_front_count) are the front array

  // Body, from the rotation centre (ARIA's RobotLengthFront/Rear, RobotWidth, RobotRadius).
  double length_front_m = 0.210;
  double length_rear_m = 0.301;
  double width_m = 0.425;
  double radius_m = 0.250;

  // Distance between the wheels implied by diff_conv (rotation = (r - l) / track), m.
  [[nodiscard]] double trackWidth() const noexcept { return 2.0 / diff_conv / 1000.0; }
};

// Parameters for a controller that named this class and subclass.
[[nodiscard]] ModelParams modelFor(std::string_view robot_class, std::string_view subclass);

// SI -> ARCOS command arguments; saturate at what the argument and the model allow.
[[nodiscard]] std::int16_t velocityArgument(double v_m_s, const ModelParams& m) noexcept;        // VEL, mm/s
[[nodiscard]] std::int16_t rotVelocityArgument(double omega_rad_s, const ModelParams& m) noexcept;  // RVEL, deg/s
// VEL2: left wheel in the high byte, right in the low byte, each a signed step count.
[[nodiscard]] std::int16_t vel2Argument(double left_m_s, double right_m_s, const ModelParams& m) noexcept;
// Accelerations for SETA / SETRA (mm/s^2, deg/s^2).
[[nodiscard]] std::int16_t accelArgument(double a_m_s2) noexcept;
[[nodiscard]] std::int16_t rotAccelArgument(double a_rad_s2) noexcept;

// ARCOS -> SI for the controller's side (the simulated Pioneer).
[[nodiscard]] double velocityFromArgument(int mm_s) noexcept;
[[nodiscard]] double rotVelocityFromArgument(int deg_s) noexcept;
struct WheelSpeeds {
  double left = 0.0;   // m/s
  double right = 0.0;  // m/s
};
[[nodiscard]] WheelSpeeds wheelsFromVel2(int value, const ModelParams& m) noexcept;

}  // namespace linenav::pioneer
