// SPDX-License-Identifier: MIT
// The simulated Pioneer: the controller's side of ARCOS, on a pseudo-terminal (the host
// opens the slave like a serial port, so the real driver runs) or on TCP (like MobileSim).
//
// It answers SYNC0/1/2 (the SYNC2 reply names the robot), OPEN and CLOSE; moves a
// sim::Unicycle (acceleration limits) from VEL, RVEL, VEL2, STOP; honours ENABLE and
// E_STOP (wheels stopped at once); sends a SIP every sip_period; and stops the wheels by
// itself when no command arrived within its watchdog time (2 s, as ARCOS).
// Its bumpers (five segments front and rear) close on contact with the same solids the
// sonar hears; the wheels do not stop by themselves (ARCOS leaves that to the host).
// Its sonar (sim_sonar.hpp) hears the obstacle segments of the world it was given plus
// any set at run time (people walking); each SIP carries the readings fired since the
// previous one, as ARCOS does, and SONAR 0 / SONAR 1 turn the firing off and on.
// Faults can be injected while it runs: outgoing bytes dropped or corrupted, SIPs delayed,
// a hang (no reading, no SIPs), a disconnect, sonar that is silent or reports garbage.
//
// Ground truth (pose, wheel speeds, commanded velocity) is published through a seqlock,
// so a test or the simulated camera can read it from any thread at any rate.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "linenav/core/clock.hpp"
#include "linenav/core/seqlock.hpp"
#include "linenav/core/types.hpp"
#include "linenav/drivers/sim/kinematics.hpp"
#include "linenav/drivers/sim/pioneer/sim_sonar.hpp"
#include "linenav/drivers/sim/world.hpp"

namespace linenav::sim {

struct SimPioneerOptions {
  std::string name = "linenav-sim";
  std::string robot_class = "Pioneer";
  std::string subclass = "p3dx-sh";
  core::Duration sip_period = std::chrono::milliseconds(100);
  core::Duration watchdog = std::chrono::seconds(2);
  core::Duration physics_step = std::chrono::milliseconds(5);
  UnicycleLimits limits;
  core::Pose2 start;
  double battery_v = 12.8;
  // What the sonar hears (world coordinates; buildScene(world).obstacles). Empty: every
  // reading is "no echo" (the model's max range).
  std::vector<Segment2> obstacles;
  SonarModelParams sonar;
  std::uint32_t seed = 1;  // fault injection and sonar noise randomness
  // SCHED_FIFO priority of the server thread: a real controller keeps its own time, so a
  // bench on a loaded machine can keep the simulated one from being starved. Empty = normal.
  std::optional<int> fifo_priority;
};

enum class SessionState : std::uint8_t { kWaitSync0, kWaitSync1, kWaitSync2, kWaitOpen, kOpen };

// Ground truth, published every physics step.
struct SimTruth {
  core::Pose2 pose;                   // true pose in the world
  core::VelocityCommand velocity;     // actual (v, omega)
  core::VelocityCommand commanded;    // what the host asked for last
  double left_wheel = 0.0;            // m/s
  double right_wheel = 0.0;           // m/s
  bool motors_enabled = false;
  bool host_connected = false;        // TCP client present / pty slave open
  SessionState session = SessionState::kWaitSync0;
  core::Timestamp time{};
  core::Timestamp last_command_time{};
  core::Timestamp estop_received{};   // receive time of the latest E_STOP
  core::Timestamp estop_wheels_stopped{};  // first physics step after it with zero wheels
  core::Timestamp watchdog_tripped_at{};
  std::uint64_t sips_sent = 0;
  std::uint64_t commands = 0;
  std::uint64_t bad_packets = 0;      // bad length or checksum from the host
  std::uint64_t ignored_commands = 0; // valid but not simulated (SETA, CONFIG, ...)
  std::uint64_t watchdog_trips = 0;
  std::uint64_t estops = 0;
  std::uint64_t sessions = 0;         // handshakes completed (OPEN received)
  std::uint64_t bytes_dropped = 0;
  std::uint64_t bytes_corrupted = 0;
  // Bumper segments touching a solid (the world's obstacles and the dynamic ones), as the
  // SIP's stall-and-bumpers word carries them: bit i = segment i from the robot's left to
  // its right (front) or right to left (rear), five each.
  std::uint8_t front_bumpers = 0;
  std::uint8_t rear_bumpers = 0;
  bool sonar_on = true;              // SONAR 0 turns it off; a new session turns it on
  std::uint64_t sonar_readings = 0;  // readings sent in SIPs
};

// Sonar faults to inject: readings stop although SONAR is on, or they carry random
// indices (also ones the robot does not have) and random ranges.
enum class SonarFault : std::uint8_t { kNone, kSilent, kGarbage };

// One command as the controller received it, for measuring the host's reaction time on
// the robot's side (e.g. fault to zero velocity or E_STOP).
struct ReceivedCommand {
  core::Timestamp time{};          // when its bytes were read
  std::uint8_t id = 0;             // ARCOS command number (pioneer::command::k...)
  int value = 0;                   // its argument, 0 when it has none
  core::VelocityCommand target;    // the setpoint after it
  bool motors_enabled = false;     // after it
};

class SimulatedPioneer {
 public:
  // How many received commands receivedCommands() keeps (the newest).
  static constexpr std::size_t kCommandLog = 8192;

  // A pty pair; the host opens slavePath() (or `link`, a symlink to it, when non-empty).
  [[nodiscard]] static std::unique_ptr<SimulatedPioneer> onPty(const std::string& link, SimPioneerOptions options = {});
  // A TCP listener on host:port (port 0: any free port, see port()). One client at a time.
  [[nodiscard]] static std::unique_ptr<SimulatedPioneer> onTcp(const std::string& host, int port,
                                                              SimPioneerOptions options = {});
  ~SimulatedPioneer();
  SimulatedPioneer(const SimulatedPioneer&) = delete;
  SimulatedPioneer& operator=(const SimulatedPioneer&) = delete;

  // What the host opens: the pty slave (or its symlink), or "tcp:HOST:PORT".
  [[nodiscard]] const std::string& address() const noexcept { return address_; }
  [[nodiscard]] const std::string& slavePath() const noexcept { return slave_path_; }
  [[nodiscard]] int port() const noexcept { return port_; }
  [[nodiscard]] SimTruth truth() const noexcept { return truth_.load(); }

  // The latest commands received in an open session, oldest first (any thread; it takes a
  // lock the server thread holds only to append).
  [[nodiscard]] std::vector<ReceivedCommand> receivedCommands() const;

  // Fault injection, callable from any thread.
  void setByteDropProbability(double p) noexcept;
  void setByteCorruptProbability(double p) noexcept;
  void setSipDelay(core::Duration d) noexcept;
  void setHang(bool hang) noexcept { hang_.store(hang, std::memory_order_release); }
  void setSonarFault(SonarFault f) noexcept { sonar_fault_.store(f, std::memory_order_release); }
  // Obstacles heard besides options.obstacles, replacing the previous set; any thread. The
  // camera does not see them (bare solids for the sonar and bumpers); people: setPeople.
  void setDynamicObstacles(std::vector<Segment2> obstacles);
  // People standing in the world, upright boxes of their size (texture "person" when left at
  // BoxDesc's default or empty): heard by the sonar and felt by the bumpers besides the
  // dynamic obstacles, and seen by the simulated camera that follows this robot
  // (cameraFollowing); replacing the previous set; any thread.
  void setPeople(std::vector<BoxDesc> people);
  // The people set last (any thread; a short lock), and how many times they were set (a
  // lock-free read: the camera copies the people only when it changed).
  [[nodiscard]] std::vector<BoxDesc> people() const;
  [[nodiscard]] std::uint64_t peopleVersion() const noexcept { return people_version_.load(std::memory_order_acquire); }
  // Drops the connection: TCP closes the client (and keeps listening); the pty is closed
  // for good (the host sees a hang-up).
  void disconnect() noexcept { disconnect_.store(true, std::memory_order_release); }

  struct Impl;  // the server's state, owned by its thread (sim_pioneer.cpp)

 private:
  SimulatedPioneer(SimPioneerOptions options);
  void start();
  void run(std::stop_token stop);
  std::unique_ptr<Impl> impl_;
  SimPioneerOptions options_;
  std::string address_;
  std::string slave_path_;
  std::string link_;
  int port_ = 0;
  core::Seqlock<SimTruth> truth_;
  std::atomic<std::uint32_t> drop_ppm_{0};
  std::atomic<std::uint32_t> corrupt_ppm_{0};
  std::atomic<std::int64_t> sip_delay_ns_{0};
  std::atomic<bool> hang_{false};
  std::atomic<SonarFault> sonar_fault_{SonarFault::kNone};
  std::atomic<bool> disconnect_{false};
  std::atomic<std::uint64_t> people_version_{0};
  std::jthread thread_;
};

}  // namespace linenav::sim
