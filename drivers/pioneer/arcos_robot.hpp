// SPDX-License-Identifier: MIT
// ArcosRobot: the Pioneer driver. It speaks ARCOS over any Transport (serial, TCP, the
// pty of the simulated Pioneer):
// - connect(): SYNC0/1/2 with retries and timeouts (closing a session left open by a
//   previous host), model parameters from the SYNC2 reply, OPEN, ENABLE 1, first SIP;
// - an I/O thread that decodes SIPs into a RobotState published through a seqlock, and
//   sends the latest motion command (VEL + RVEL, or VEL2), or PULSE, every
//   command_period (<= 500 ms, well inside the controller's ~2 s watchdog);
// - link loss: no SIP for link_timeout, or the transport closing, marks the link lost
//   with a reason; the reconnect policy decides whether to handshake again;
// - disconnect(): zero velocity, ENABLE 0, CLOSE.
// Motion and stop requests from other threads are atomics only: no mutex, no spinning. The
// latest motion setpoint and the e-stop latch share one 64-bit word, so a motion command
// racing an emergency stop either lands before it (and is overwritten by zero) or sees
// the latch and is refused: no stale setpoint can survive an e-stop and reappear when the
// motors are enabled again. emergencyStop() first sets the I/O thread's E_STOP request
// bit, before touching anything else.
//
// The I/O thread can be pinned and run SCHED_FIFO (io_cpu, io_priority): it should run above
// every thread that reads state() or sends commands, so a reader never preempts it in the
// middle of publishing a state and the port is served whatever the stages do.
//
// Resolution is the protocol's: VEL in 1 mm/s, RVEL in 1 deg/s (0.0175 rad/s), VEL2 in
// 20 mm/s wheel steps; commands are rounded to it in the codec.
#pragma once

#include <atomic>
#include <cstring>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <type_traits>

#include "linenav/core/seqlock.hpp"
#include "linenav/core/thread.hpp"
#include "linenav/drivers/pioneer/codec.hpp"
#include "linenav/drivers/pioneer/model.hpp"
#include "linenav/drivers/pioneer/robot.hpp"
#include "linenav/drivers/pioneer/sip.hpp"
#include "linenav/drivers/pioneer/transport.hpp"

namespace linenav::pioneer {

enum class ReconnectPolicy : std::uint8_t { kNever, kAlways };

// The robot state as the I/O thread publishes it: one writer, readers on any thread that
// never wait for the writer. Three slots, each a small seqlock; the writer fills the slot
// after the published one and then publishes it. A reader copies the published slot and is
// only torn (and retries) if the writer published twice more meanwhile, which it cannot do
// while that reader has preempted it on the same CPU: a high-priority reader (the watchdog)
// never spins on a low-priority writer, unlike a single seqlock.
template <typename T>
class TripleSnapshot {
  static_assert(std::is_trivially_copyable_v<T>, "copied as raw words");
  static constexpr std::size_t kWords = (sizeof(T) + sizeof(std::uint64_t) - 1) / sizeof(std::uint64_t);

 public:
  TripleSnapshot() noexcept { store(T{}); }
  // Writer only.
  void store(const T& value) noexcept {
    std::uint64_t words[kWords] = {};
    std::memcpy(words, &value, sizeof(T));
    const std::uint32_t next = (published_.load(std::memory_order_relaxed) + 1) % 3;
    Slot& s = slots_[next];
    const std::uint64_t seq = s.seq.load(std::memory_order_relaxed);
    s.seq.store(seq + 1, std::memory_order_relaxed);
    for (std::size_t i = 0; i < kWords; ++i) s.data[i].store(words[i], std::memory_order_release);
    s.seq.store(seq + 2, std::memory_order_release);
    published_.store(next, std::memory_order_release);
  }
  [[nodiscard]] T load() const noexcept {
    std::uint64_t words[kWords];
    for (;;) {
      const Slot& s = slots_[published_.load(std::memory_order_acquire)];
      const std::uint64_t s1 = s.seq.load(std::memory_order_acquire);
      if (s1 & 1) continue;
      for (std::size_t i = 0; i < kWords; ++i) words[i] = s.data[i].load(std::memory_order_acquire);
      if (s.seq.load(std::memory_order_relaxed) == s1) break;
    }
    T value;
    std::memcpy(&value, words, sizeof(T));
    return value;
  }

 private:
  struct alignas(64) Slot {
    std::atomic<std::uint64_t> seq{0};
    std::atomic<std::uint64_t> data[kWords]{};
  };
  Slot slots_[3];
  std::atomic<std::uint32_t> published_{0};
};

struct ArcosOptions {
  int baud = 9600;                                                      // serial only
  core::Duration connect_timeout = std::chrono::seconds(2);             // TCP connect
  core::Duration sync_timeout = std::chrono::milliseconds(300);         // per SYNC reply
  int sync_attempts = 4;
  core::Duration first_sip_timeout = std::chrono::seconds(1);
  core::Duration command_period = std::chrono::milliseconds(200);       // <= 500 ms
  core::Duration link_timeout = std::chrono::seconds(1);                // no SIP -> lost
  ReconnectPolicy reconnect = ReconnectPolicy::kNever;
  core::Duration reconnect_delay = std::chrono::milliseconds(500);
  std::optional<int> io_cpu;       // pin the I/O thread to this CPU
  std::optional<int> io_priority;  // SCHED_FIFO priority of the I/O thread (falls back with a warning)
  bool use_vel2 = false;       // send command() as VEL2 wheel speeds instead of VEL + RVEL
  bool enable_motors = true;   // ENABLE 1 after OPEN
  std::optional<ModelParams> model;  // overrides the model named in the SYNC2 reply
  // Opens the byte stream; empty: openTransport(address, baud, connect_timeout).
  std::function<std::unique_ptr<Transport>()> open;
};

// Throws RobotError naming the option when a value is out of range.
void validate(const ArcosOptions& options);

class ArcosRobot final : public Robot {
 public:
  explicit ArcosRobot(std::string address, ArcosOptions options = {});
  ~ArcosRobot() override;
  ArcosRobot(const ArcosRobot&) = delete;
  ArcosRobot& operator=(const ArcosRobot&) = delete;

  void connect() override;
  void disconnect() noexcept override;
  void command(core::VelocityCommand cmd) noexcept override;
  void commandWheels(double left, double right) noexcept override;
  void stop() noexcept override;
  void emergencyStop() noexcept override;
  void enableMotors(bool on) noexcept override;
  [[nodiscard]] RobotState state() const noexcept override { return state_.load(); }
  [[nodiscard]] RobotIdentity identity() const override;

  [[nodiscard]] const ModelParams& model() const noexcept { return model_; }
  [[nodiscard]] const std::string& address() const noexcept { return address_; }
  // Motion commands refused because an emergency stop was latched.
  [[nodiscard]] std::uint64_t refusedCommands() const noexcept { return refused_.load(std::memory_order_relaxed); }
  // What the I/O thread got when it started (pinning, SCHED_FIFO), for status and logs.
  [[nodiscard]] const core::ThreadReport& ioThread() const noexcept { return io_report_; }

  // The motion word (public for its unit test): kind in bits 62-63, the e-stop latch in bit
  // 61, a in bits 31-60 (30 bits, signed) and b in bits 0-30 (31 bits, signed). Velocity: a
  // = v in 10 um/s, b = omega in 1 urad/s; wheels: both in 10 um/s. Far finer than the
  // protocol (1 mm/s, 1 deg/s), and values beyond the fields are clamped.
  struct Motion {
    enum class Kind : std::uint8_t { kNone, kVelocity, kWheels };
    Kind kind = Kind::kNone;
    double a = 0.0;  // v or left wheel
    double b = 0.0;  // omega or right wheel
    bool latched = false;
  };
  [[nodiscard]] static std::uint64_t pack(const Motion& m) noexcept;
  // The setpoint the I/O thread sends next (latched: PULSE only).
  [[nodiscard]] Motion setpoint() const noexcept { return unpack(motion_.load(std::memory_order_acquire)); }
  [[nodiscard]] static Motion unpack(std::uint64_t word) noexcept;

 private:
  // Replaces the setpoint unless the e-stop is latched; false when refused.
  bool publishMotion(Motion::Kind kind, double a, double b) noexcept;
  [[nodiscard]] bool latched() const noexcept;
  std::unique_ptr<Transport> openLink();
  // Handshake on `link`; returns an empty string on success, else what failed. `model`
  // receives the parameters for the robot that answered.
  std::string handshake(Transport& link, Identity& identity, ModelParams& model);
  bool waitFor(Transport& link, std::uint8_t type, core::Duration timeout, Packet& out, bool close_open_session);
  void run(std::stop_token stop);
  bool serviceLink(std::stop_token& stop);
  void handlePacket(const Packet& packet, core::Timestamp t);
  bool send(const Frame& frame) noexcept;
  bool sendMotion(const Motion& m) noexcept;
  void markLost(const std::string& reason) noexcept;
  void publish() noexcept;
  void shutdownLink() noexcept;

  std::string address_;
  ArcosOptions options_;
  ModelParams model_;
  TripleSnapshot<RobotState> state_;
  core::Seqlock<Identity> identity_;
  std::atomic<std::uint64_t> motion_{0};             // the motion word (pack()); any thread
  std::atomic<std::uint64_t> motion_generation_{0};  // bumped after each change of motion_
  std::atomic<std::uint32_t> requests_{0};
  std::atomic<std::uint64_t> refused_{0};
  core::ThreadReport io_report_;

  // Owned by the I/O thread once it runs (by connect() before).
  std::unique_ptr<Transport> link_;
  PacketDecoder decoder_;
  Odometry odometry_;
  RobotState st_;
  Packet first_sip_;  // the SIP that ended the handshake
  std::uint64_t sent_generation_ = 0;
  core::Timestamp last_command_sent_{};
  core::Timestamp last_sip_{};
  std::jthread io_;
};

}  // namespace linenav::pioneer
