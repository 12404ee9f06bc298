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
// Motion and stop requests from other threads are atomics and a seqlock: no mutex.
//
// Resolution is the protocol's: VEL in 1 mm/s, RVEL in 1 deg/s (0.0175 rad/s), VEL2 in
// 20 mm/s wheel steps; commands are rounded to it in the codec.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "linenav/drivers/pioneer/codec.hpp"
#include "linenav/drivers/pioneer/model.hpp"
#include "linenav/drivers/pioneer/robot.hpp"
#include "linenav/core/seqlock.hpp"
#include "linenav/drivers/pioneer/sip.hpp"
#include "linenav/drivers/pioneer/transport.hpp"

namespace linenav::pioneer {

enum class ReconnectPolicy : std::uint8_t { kNever, kAlways };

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

 private:
  struct Motion {
    enum class Kind : std::uint8_t { kNone, kVelocity, kWheels };
    Kind kind = Kind::kNone;
    double a = 0.0;  // v or left wheel
    double b = 0.0;  // omega or right wheel
    std::uint64_t generation = 0;
  };

  void publishMotion(Motion::Kind kind, double a, double b) noexcept;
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
  core::Seqlock<RobotState> state_;
  core::Seqlock<Identity> identity_;
  core::Seqlock<Motion> motion_;
  std::atomic_flag motion_writer_ = ATOMIC_FLAG_INIT;  // writers only; readers never wait
  std::atomic<std::uint64_t> motion_generation_{0};
  std::atomic<std::uint32_t> requests_{0};
  std::atomic<bool> estop_latched_{false};
  std::atomic<std::uint64_t> refused_{0};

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
