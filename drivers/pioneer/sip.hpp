// SPDX-License-Identifier: MIT
// The standard server information packet (SIP, type 0x32 stopped / 0x33 moving) that
// ARCOS sends every ~100 ms, in robot units as it is on the wire, and the odometry that
// turns successive SIPs into an SI pose.
//
// Layout after the type byte (little-endian): x, y (uint16, 15 bits used, wrapping),
// heading (int16, 4096 per turn), left and right wheel speed (int16), battery (uint8,
// 0.1 V), stall and bumpers (uint16: bit 0 left stall, bits 1-7 rear bumpers; bit 8 right
// stall, bits 9-15 front bumpers), control (int16, heading setpoint), flags (uint16, bit 0
// motors enabled), compass (uint8, 2 deg), sonar count (uint8) and per reading an index
// (uint8) and a range (uint16). Optional tail, each part present only if bytes remain:
// analog port (uint16), analog, digital in, digital out (uint8 each); battery (uint16,
// 0.1 V); charge state (uint8); rotational velocity (int16, 0.1 deg/s); fault flags
// (uint16).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <utility>

#include "linenav/core/types.hpp"
#include "linenav/drivers/pioneer/codec.hpp"
#include "linenav/drivers/pioneer/model.hpp"

namespace linenav::pioneer {

inline constexpr std::size_t kMaxSonar = 32;

struct SonarReading {
  std::uint8_t index = 0;
  std::uint16_t range = 0;  // range units (mm * RangeConvFactor)
};

struct Sip {
  std::uint8_t type = packet_type::kSipStopped;
  std::uint16_t x = 0;  // 15 bits
  std::uint16_t y = 0;  // 15 bits
  std::int16_t heading = 0;
  std::int16_t left_velocity = 0;
  std::int16_t right_velocity = 0;
  std::uint8_t battery_decivolts = 0;
  std::uint16_t stall_bumpers = 0;
  std::int16_t control = 0;
  std::uint16_t flags = 0;
  std::uint8_t compass = 0;
  std::uint8_t sonar_count = 0;
  std::array<SonarReading, kMaxSonar> sonar{};
  // A sonar section whose count runs past the packet's data is malformed: its readings and
  // the tail after it (whose place is then unknown) are dropped, the fixed part is kept.
  bool sonar_malformed = false;
  std::uint8_t sonar_dropped = 0;  // readings the packet announced but `sonar` does not hold
  // Optional tail; `tail_fields` says how many of the groups below were present
  // (0 none, 1 I/O, 2 + battery, 3 + charge state, 4 + rotational velocity, 5 + faults).
  int tail_fields = 0;
  std::uint16_t analog_port = 0;
  std::uint8_t analog = 0;
  std::uint8_t digital_in = 0;
  std::uint8_t digital_out = 0;
  std::uint16_t battery_x10 = 0;
  std::uint8_t charge_state = 0;
  std::int16_t rot_velocity_decideg = 0;
  std::uint16_t fault_flags = 0;

  [[nodiscard]] bool motorsEnabled() const noexcept { return (flags & 0x0001) != 0; }
  [[nodiscard]] bool leftStall() const noexcept { return (stall_bumpers & 0x0001) != 0; }
  [[nodiscard]] bool rightStall() const noexcept { return (stall_bumpers & 0x0100) != 0; }
  [[nodiscard]] std::uint8_t rearBumpers() const noexcept { return (stall_bumpers >> 1) & 0x7F; }
  [[nodiscard]] std::uint8_t frontBumpers() const noexcept { return (stall_bumpers >> 9) & 0x7F; }
};

// Parses a standard SIP; nullopt when the type is not 0x32/0x33 or the data end inside
// the fixed part. A sonar list that runs past the data is dropped (sonar_malformed) and
// the rest of the SIP kept; readings beyond kMaxSonar are dropped and counted in
// sonar_dropped; a truncated tail group is ignored.
[[nodiscard]] std::optional<Sip> parseSip(const Packet& packet) noexcept;
// Encodes a SIP with as much of the tail as `tail_fields` says (the simulated Pioneer).
[[nodiscard]] Frame encodeSip(const Sip& sip) noexcept;

// SYNC2 reply: the robot's name, class and subclass as NUL-terminated strings.
struct Identity {
  std::array<char, 64> name{};
  std::array<char, 64> robot_class{};
  std::array<char, 64> subclass{};
};
[[nodiscard]] Identity parseIdentity(const Packet& packet) noexcept;
[[nodiscard]] std::optional<Frame> encodeIdentity(std::string_view name, std::string_view robot_class,
                                                  std::string_view subclass) noexcept;

// Turns the wrapping 15-bit positions and 12-bit heading of successive SIPs into a
// continuous SI pose. The first SIP sets the pose (positions sign-extended from 15 bits);
// afterwards each SIP adds the shortest wrapped difference to the previous one.
class Odometry {
 public:
  explicit Odometry(ModelParams model = {}) noexcept : model_(std::move(model)) {}
  void reset() noexcept { started_ = false; }
  void setModel(const ModelParams& model) noexcept { model_ = model; }
  core::Pose2 update(const Sip& sip) noexcept;
  [[nodiscard]] const core::Pose2& pose() const noexcept { return pose_; }

 private:
  ModelParams model_;
  bool started_ = false;
  std::int64_t x_units_ = 0;
  std::int64_t y_units_ = 0;
  std::uint16_t last_x_ = 0;
  std::uint16_t last_y_ = 0;
  core::Pose2 pose_;
};

// SI velocities from a SIP: (left, right) wheel speeds in m/s, forward speed, yaw rate.
struct SipVelocities {
  double left = 0.0;
  double right = 0.0;
  double v = 0.0;
  double omega = 0.0;
};
[[nodiscard]] SipVelocities sipVelocities(const Sip& sip, const ModelParams& m) noexcept;

// SI -> wire helpers for the controller's side.
[[nodiscard]] std::uint16_t positionUnits(double metres, const ModelParams& m) noexcept;
[[nodiscard]] std::int16_t headingUnits(double theta, const ModelParams& m) noexcept;

}  // namespace linenav::pioneer
