// SPDX-License-Identifier: MIT
// The face every robot shows the rest of linenav: the Pioneer over ARCOS (serial or TCP),
// and the simulated Pioneer, which is reached through the same ARCOS driver over a pty so
// the tests and the demo run the real code path.
//
// Commands are SI (m/s, rad/s). The robot keeps resending the latest command; a command
// that should stop the robot has to be a zero command, stop() or emergencyStop().
#pragma once

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "linenav/core/clock.hpp"
#include "linenav/core/types.hpp"

namespace linenav::pioneer {

class RobotError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class LinkState : std::uint8_t { kDisconnected, kConnecting, kConnected, kLost };
[[nodiscard]] const char* toString(LinkState s) noexcept;

inline constexpr std::size_t kStateSonar = 32;

// One published snapshot (trivially copyable: it travels through a seqlock).
struct RobotState {
  LinkState link = LinkState::kDisconnected;
  std::array<char, 96> link_reason{};  // why the link is lost, NUL-terminated

  core::Pose2 pose;          // odometry frame, m and rad
  double v = 0.0;            // m/s, from the wheel speeds
  double omega = 0.0;        // rad/s
  double left_wheel = 0.0;   // m/s
  double right_wheel = 0.0;  // m/s
  double battery_v = 0.0;
  bool motors_enabled = false;
  bool left_stall = false;
  bool right_stall = false;
  bool estop_latched = false;  // emergencyStop() was called and not released
  std::uint8_t front_bumpers = 0;
  std::uint8_t rear_bumpers = 0;
  std::array<double, kStateSonar> sonar_m{};  // latest range per sonar index, m
  std::uint32_t sonar_seen = 0;               // bit i: sonar i has reported
  std::array<core::Timestamp, kStateSonar> sonar_time{};  // receive time of sonar i's latest reading

  core::Timestamp sip_time{};  // receive time of the latest SIP
  core::Timestamp command_time{};  // send time of the latest motion command or PULSE
  std::uint64_t sips = 0;
  std::uint64_t bad_packets = 0;     // bad length or checksum, dropped
  std::uint64_t garbage_bytes = 0;   // skipped while resynchronising
  std::uint64_t malformed_sips = 0;  // SIPs with a good checksum that did not parse
  // Sonar readings dropped: malformed sonar sections (their announced count), readings
  // beyond what a SIP holds, and readings for a sonar index the robot model does not have.
  std::uint64_t malformed_sonar = 0;
  std::uint64_t commands_sent = 0;
  std::uint64_t write_failures = 0;
  std::uint64_t reconnects = 0;

  [[nodiscard]] std::string reason() const { return std::string(link_reason.data()); }
};

struct RobotIdentity {
  std::string name;
  std::string robot_class;
  std::string subclass;
  bool model_known = true;  // false: conversion factors are the P3-DX defaults
};

class Robot {
 public:
  virtual ~Robot() = default;

  // Connects (handshake, motors on). Throws RobotError saying what failed.
  virtual void connect() = 0;
  // Stops the wheels, turns the motors off and closes the connection. Never throws.
  virtual void disconnect() noexcept = 0;

  // The latest (v, omega); sent at once and then repeated until replaced.
  virtual void command(core::VelocityCommand cmd) noexcept = 0;
  // Independent wheel speeds (m/s), the same way.
  virtual void commandWheels(double left, double right) noexcept = 0;
  // Zero velocity (decelerating).
  virtual void stop() noexcept = 0;
  // Stops at once, motors off, and ignores motion commands until enableMotors(true).
  virtual void emergencyStop() noexcept = 0;
  virtual void enableMotors(bool on) noexcept = 0;

  [[nodiscard]] virtual RobotState state() const noexcept = 0;
  [[nodiscard]] virtual RobotIdentity identity() const = 0;
};

}  // namespace linenav::pioneer
