// SPDX-License-Identifier: MIT
// The obstacle governor: lowers the command of the control law (never raises it) when the
// sonar ranges (or the front bumpers) say something is in the way, stops the robot before
// it, waits, and resumes with a ramp once the way has been clear for a while.
//
// Guarantees, for every update():
// - the output is (s v, s omega) with s in [0, 1] for a forward command (the curvature of
//   the law's path is kept while slowing), and v >= 0: the governor never reverses and
//   never lets a reverse command through;
// - blocked: v = 0, and omega = 0 unless the command is a rotation in place (v = 0) and
//   nothing is within radius + rotate_margin of the rotation centre all round;
// - a rotation in place (v_in = 0) is let through only when nothing is within
//   radius + rotate_margin, in any state;
// - when no front transducer has given a reading within silent_timeout (never, the sonar
//   off, or only garbage), the state is blocked (reason sonar_silent);
// - a non-finite or negative range is garbage: counted once per new reading, otherwise
//   treated as no reading (so it cannot keep a transducer from falling silent);
// - no allocation after construction; update() is noexcept.
// It is one stage of the command's path, not the last word: the safety gate, the
// watchdog and the latches still decide after it.
//
// Where things are: the robot frame has x forward, y left, origin at the rotation centre.
// The "gap" of an echo is how far the robot can drive along its current arc (curvature
// omega / v of the law's command) before its front reaches the echo, for echoes inside the
// swept corridor (half width + corridor_margin either side of the arc). A reading at range
// r from transducer i is placed at the beam axis and at +-cone_spread of the half beam
// width (the object may be anywhere in the beam; the whole beam beside a wall would stop
// the robot in any narrow corridor), at distance r.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "linenav/core/clock.hpp"
#include "linenav/core/config.hpp"
#include "linenav/core/obstacle_state.hpp"
#include "linenav/core/types.hpp"

namespace linenav::control {

// One range sensor in the robot frame: position (m) and beam axis (rad, 0 = ahead).
struct RangeSensor {
  double x = 0.0;
  double y = 0.0;
  double heading = 0.0;
};

// The robot's body and sonar ring (the caller fills it from pioneer::ModelParams).
struct ObstacleGeometry {
  std::vector<RangeSensor> sonar;    // per sonar index
  std::size_t front_count = 8;       // indices [0, front_count) look forward
  double cone = 0.5235987755982988;  // rad, full beam width (30 deg)
  double max_range = 5.0;            // m; a reading at or beyond is "no echo"
  double length_front = 0.210;       // m, rotation centre to the front of the body
  double half_width = 0.2125;        // m
  double radius = 0.250;             // m, circumscribed radius about the rotation centre
};

// The config's obstacle section itself (core::ObstacleConfig: its fields, and defaults that
// are the shipped ones, documented in conf/linenavd.yaml), with the governor's checks.
struct ObstacleGovernorParams : core::ObstacleConfig {
  // The first parameter at fault as "obstacle.NAME = VALUE: must be ...", or nothing.
  [[nodiscard]] std::optional<std::string> validate() const;
  // The config's obstacle section (conf/linenavd.yaml); validate() still applies.
  [[nodiscard]] static ObstacleGovernorParams fromConfig(const core::ObstacleConfig& c) noexcept;
};

// The state and the reason, with their names (core/obstacle_state.hpp).
using core::BlockReason;
using core::ObstacleState;
using core::toString;

// One cycle's sonar and bumper data; spans index by sonar number.
struct ObstacleInput {
  std::span<const double> range_m;        // latest range per sonar index
  std::span<const core::Timestamp> time;  // when each was received; {} = never
  std::uint8_t front_bumpers = 0;         // bit per front bumper segment, nonzero = pressed
  core::Timestamp now{};
};

// Trivially copyable: it goes into the status snapshot and the run log.
struct ObstacleStatus {
  ObstacleState state = ObstacleState::clear;
  BlockReason reason = BlockReason::none;  // why blocked (none otherwise)
  int transducer = -1;                     // of the nearest echo in the corridor, -1 none
  double nearest_range = -1.0;             // its sonar range, m (-1 none)
  double nearest_gap = -1.0;               // its gap, m (-1 none)
  double blocked_s = 0.0;                  // time in the current block, s
  double clear_s = 0.0;                    // while blocked: time the way has been clear, s
  bool resuming = false;                   // the speed cap is ramping up after a block
  bool rotation_refused = false;
  double speed_factor = 1.0;  // s of this cycle's output
};

struct ObstacleCounters {
  std::uint64_t garbage_readings = 0;   // non-finite or negative ranges
  std::uint64_t readings = 0;           // new readings seen
  std::uint64_t blocks = 0;             // entries into blocked
  std::uint64_t silent_blocks = 0;      // ... of which for silent front sonar
  std::uint64_t rotations_refused = 0;  // cycles a rotation in place was held
};

struct GovernorOutput {
  core::VelocityCommand command;
  ObstacleStatus status;
};

class ObstacleGovernor {
 public:
  // Throws std::invalid_argument with validate()'s message, or naming the geometry at fault.
  ObstacleGovernor(ObstacleGovernorParams params, ObstacleGeometry geometry);

  // `command` is the law's (after the speed profile); returns what may be sent.
  [[nodiscard]] GovernorOutput update(core::VelocityCommand command, const ObstacleInput& in) noexcept;
  // Forgets the block and the ramp (a new run); counters stay.
  void reset() noexcept;

  [[nodiscard]] const ObstacleStatus& status() const noexcept { return status_; }
  [[nodiscard]] const ObstacleCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] const ObstacleGovernorParams& params() const noexcept { return params_; }

 private:
  struct Nearest {
    int transducer = -1;
    double range = -1.0;
    double gap = -1.0;
  };
  void noteReadings(const ObstacleInput& in) noexcept;
  [[nodiscard]] bool frontSilent(const ObstacleInput& in) const noexcept;
  [[nodiscard]] bool fresh(const ObstacleInput& in, std::size_t i) const noexcept;
  [[nodiscard]] Nearest nearestInCorridor(const ObstacleInput& in, double curvature) const noexcept;
  [[nodiscard]] bool somethingWithinRotationRadius(const ObstacleInput& in) const noexcept;

  ObstacleGovernorParams params_;
  ObstacleGeometry geometry_;
  std::vector<core::Timestamp> last_seen_;  // per index: the reading last counted
  ObstacleStatus status_;
  ObstacleCounters counters_;
  double last_v_ = 0.0;  // the previous output's v
  core::Timestamp blocked_since_{};
  core::Timestamp clear_since_{};   // while blocked; {} = not clear
  core::Timestamp resume_start_{};  // {} = no ramp
};

}  // namespace linenav::control
