// SPDX-License-Identifier: MIT
// Model parameters and SI <-> ARCOS conversions; see model.hpp.
#include "linenav/drivers/pioneer/model.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>

namespace linenav::pioneer {

namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::int16_t saturate16(double x) noexcept {
  return static_cast<std::int16_t>(std::clamp(std::lround(x), -32767L, 32767L));
}

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

}  // namespace

std::vector<SonarTransducer> p3dxSonarRing() {
  constexpr double d = std::numbers::pi / 180.0;
  // {x mm, y mm, heading deg}; the rear array mirrors the front one behind the axle.
  constexpr double ring[16][3] = {{69, 136, 90},     {114, 119, 50},     {148, 78, 30},     {166, 27, 10},
                                  {166, -27, -10},   {148, -78, -30},    {114, -119, -50},  {69, -136, -90},
                                  {-157, -136, -90}, {-203, -119, -130}, {-237, -78, -150}, {-255, -27, -170},
                                  {-255, 27, 170},   {-237, 78, 150},    {-203, 119, 130},  {-157, 136, 90}};
  std::vector<SonarTransducer> out;
  out.reserve(16);
  for (const auto& u : ring) out.push_back({u[0] / 1000.0, u[1] / 1000.0, u[2] * d});
  return out;
}

ModelParams modelFor(std::string_view robot_class, std::string_view subclass) {
  ModelParams m;  // P3-DX with the SH controller
  const std::string sub = lower(subclass);
  m.subclass = sub.empty() ? std::string("p3dx-sh") : sub;
  if (sub == "p3dx-sh" || sub == "p3dx-sh-lms") return m;
  if (sub == "p3dx") {
    m.dist_conv_mm = 0.485;  // the pre-SH P3-DX controller counts half-millimetres
    return m;
  }
  (void)robot_class;
  m.known = false;
  return m;
}

std::int16_t velocityArgument(double v_m_s, const ModelParams& m) noexcept {
  const double v = std::clamp(v_m_s, -m.max_v, m.max_v);
  return saturate16(v * 1000.0);
}

std::int16_t rotVelocityArgument(double omega_rad_s, const ModelParams& m) noexcept {
  const double w = std::clamp(omega_rad_s, -m.max_omega, m.max_omega);
  return saturate16(w * kRadToDeg);
}

std::int16_t vel2Argument(double left_m_s, double right_m_s, const ModelParams& m) noexcept {
  const auto step = [&m](double v) {
    const long s = std::lround(std::clamp(v, -m.max_v, m.max_v) * 1000.0 / m.vel2_divisor_mm_s);
    return static_cast<std::uint8_t>(static_cast<std::int8_t>(std::clamp(s, -128L, 127L)));
  };
  const std::uint16_t word = static_cast<std::uint16_t>((step(left_m_s) << 8) | step(right_m_s));
  return static_cast<std::int16_t>(word);
}

std::int16_t accelArgument(double a_m_s2) noexcept { return saturate16(a_m_s2 * 1000.0); }
std::int16_t rotAccelArgument(double a_rad_s2) noexcept { return saturate16(a_rad_s2 * kRadToDeg); }

double velocityFromArgument(int mm_s) noexcept { return mm_s / 1000.0; }
double rotVelocityFromArgument(int deg_s) noexcept { return deg_s / kRadToDeg; }

WheelSpeeds wheelsFromVel2(int value, const ModelParams& m) noexcept {
  const std::uint16_t word = static_cast<std::uint16_t>(static_cast<std::int16_t>(value));
  const auto left = static_cast<std::int8_t>(word >> 8);
  const auto right = static_cast<std::int8_t>(word & 0xFF);
  return {left * m.vel2_divisor_mm_s / 1000.0, right * m.vel2_divisor_mm_s / 1000.0};
}

}  // namespace linenav::pioneer
