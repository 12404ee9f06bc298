// SPDX-License-Identifier: MIT
// The ARCOS client; see arcos_robot.hpp.
#include "linenav/drivers/pioneer/arcos_robot.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "linenav/core/thread.hpp"

namespace linenav::pioneer {

namespace {

constexpr std::uint32_t kRequestEStop = 1u << 0;
constexpr std::uint32_t kRequestMotorsOn = 1u << 1;
constexpr std::uint32_t kRequestMotorsOff = 1u << 2;

// The I/O thread never sleeps longer than this between looks at its requests.
constexpr core::Duration kPollSlice = std::chrono::milliseconds(5);
constexpr core::Duration kWriteTimeout = std::chrono::milliseconds(100);

long long toMs(core::Duration d) { return std::chrono::duration_cast<std::chrono::milliseconds>(d).count(); }

void setReason(RobotState& s, const std::string& reason) noexcept {
  std::snprintf(s.link_reason.data(), s.link_reason.size(), "%s", reason.c_str());
}

}  // namespace

const char* toString(LinkState s) noexcept {
  switch (s) {
    case LinkState::kDisconnected: return "disconnected";
    case LinkState::kConnecting: return "connecting";
    case LinkState::kConnected: return "connected";
    case LinkState::kLost: return "lost";
  }
  return "unknown";
}

void validate(const ArcosOptions& o) {
  const auto bad = [](const std::string& what) { throw RobotError("robot option " + what); };
  if (o.command_period <= core::Duration::zero() || o.command_period > std::chrono::milliseconds(500)) {
    bad("command_period = " + std::to_string(toMs(o.command_period)) +
        " ms: must be > 0 and <= 500 ms (the controller stops the robot after ~2 s without a command)");
  }
  if (o.link_timeout <= o.command_period) {
    bad("link_timeout = " + std::to_string(toMs(o.link_timeout)) + " ms: must be longer than command_period");
  }
  if (o.sync_timeout <= core::Duration::zero()) bad("sync_timeout must be > 0");
  if (o.sync_attempts < 1) bad("sync_attempts = " + std::to_string(o.sync_attempts) + ": must be >= 1");
  if (o.first_sip_timeout <= core::Duration::zero()) bad("first_sip_timeout must be > 0");
  if (o.reconnect_delay < core::Duration::zero()) bad("reconnect_delay must be >= 0");
}

ArcosRobot::ArcosRobot(std::string address, ArcosOptions options)
    : address_(std::move(address)), options_(std::move(options)) {
  validate(options_);
  if (options_.model) model_ = *options_.model;
}

ArcosRobot::~ArcosRobot() { disconnect(); }

std::unique_ptr<Transport> ArcosRobot::openLink() {
  if (options_.open) return options_.open();
  return openTransport(address_, options_.baud, options_.connect_timeout);
}

bool ArcosRobot::send(const Frame& frame) noexcept {
  if (!link_) return false;
  const IoResult r = link_->write(frame.view(), kWriteTimeout);
  if (r.status != IoStatus::kOk) {
    ++st_.write_failures;
    return false;
  }
  ++st_.commands_sent;
  return true;
}

bool ArcosRobot::waitFor(Transport& link, std::uint8_t type, core::Duration timeout, Packet& out,
                         bool close_open_session) {
  const core::Timestamp deadline = core::now() + timeout;
  std::uint8_t buf[256];
  bool found = false;
  bool saw_sip = false;
  while (!found && !saw_sip) {
    const core::Duration left = deadline - core::now();
    if (left <= core::Duration::zero()) return false;
    const IoResult r = link.read(buf, left);
    if (r.status == IoStatus::kClosed || r.status == IoStatus::kError) {
      throw RobotError(address_ + ": connection closed during the handshake" +
                       (r.error ? std::string(": ") + std::strerror(r.error) : std::string()));
    }
    if (r.status != IoStatus::kOk) continue;
    decoder_.feed({buf, r.bytes}, [&](const Packet& p) {
      if (found) return;
      if (p.type == type) {
        out = p;
        found = true;
      } else if (packet_type::isStandardSip(p.type)) {
        saw_sip = true;
      }
    });
  }
  if (!found && saw_sip && close_open_session) {
    // The controller is still open from an earlier host: SYNC0 reads as PULSE there.
    // CLOSE ends that session so the next attempt starts from SYNC0.
    (void)link.write(encodePacket(command::kClose).view(), kWriteTimeout);
  }
  return found;
}

std::string ArcosRobot::handshake(Transport& link, Identity& identity, ModelParams& model) {
  decoder_.reset();
  Packet reply;
  int attempt = 0;
  std::uint8_t failed_step = command::kSync0;
  for (; attempt < options_.sync_attempts; ++attempt) {
    link.discardInput();
    decoder_.reset();
    bool ok = true;
    for (std::uint8_t step : {command::kSync0, command::kSync1, command::kSync2}) {
      if (link.write(encodePacket(step).view(), kWriteTimeout).status != IoStatus::kOk) {
        return "cannot write SYNC" + std::to_string(step);
      }
      if (!waitFor(link, step, options_.sync_timeout, reply, step == command::kSync0)) {
        failed_step = step;
        ok = false;
        break;
      }
    }
    if (ok) break;
  }
  if (attempt == options_.sync_attempts) {
    return "no reply to SYNC" + std::to_string(failed_step) + " in " + std::to_string(options_.sync_attempts) +
           " attempts of " + std::to_string(toMs(options_.sync_timeout)) +
           " ms (is the robot on, the cable in and the baud right?)";
  }
  identity = parseIdentity(reply);
  model = options_.model ? *options_.model : modelFor(identity.robot_class.data(), identity.subclass.data());
  odometry_.setModel(model);
  odometry_.reset();
  if (link.write(encodePacket(command::kOpen).view(), kWriteTimeout).status != IoStatus::kOk) {
    return "cannot write OPEN";
  }
  if (options_.enable_motors && !latched()) {
    (void)link.write(encodePacket(command::kEnable, std::int16_t{1}).view(), kWriteTimeout);
  }
  // The first SIP proves the session is really open.
  const core::Timestamp deadline = core::now() + options_.first_sip_timeout;
  for (;;) {
    const core::Duration left = deadline - core::now();
    if (left <= core::Duration::zero()) {
      return "handshake done but no SIP within " + std::to_string(toMs(options_.first_sip_timeout)) + " ms of OPEN";
    }
    if (waitFor(link, packet_type::kSipStopped, left, first_sip_, false)) break;
    if (waitFor(link, packet_type::kSipMoving, std::chrono::milliseconds(1), first_sip_, false)) break;
  }
  return {};
}

void ArcosRobot::connect() {
  if (io_.joinable()) {
    if (state_.load().link == LinkState::kConnected) throw RobotError(address_ + ": already connected");
    // A lost link whose thread ended (or is retrying): start over from here.
    io_.request_stop();
    io_.join();
    link_.reset();
  }
  st_ = RobotState{};
  st_.link = LinkState::kConnecting;
  state_.store(st_);
  try {
    link_ = openLink();
  } catch (const TransportError& e) {
    st_.link = LinkState::kDisconnected;
    setReason(st_, e.what());
    state_.store(st_);
    throw RobotError(e.what());
  }
  Identity id;
  ModelParams model;
  std::string failure;
  try {
    failure = handshake(*link_, id, model);
  } catch (const RobotError& e) {
    failure = e.what();
  }
  if (!failure.empty()) {
    link_.reset();
    st_.link = LinkState::kDisconnected;
    setReason(st_, failure);
    state_.store(st_);
    throw RobotError(address_ + ": " + failure);
  }
  identity_.store(id);
  model_ = model;  // only here, before the I/O thread runs: model() needs no lock
  st_.link = LinkState::kConnected;
  handlePacket(first_sip_, core::now());
  last_command_sent_ = core::Timestamp{};
  sent_generation_ = motion_generation_.load(std::memory_order_acquire);
  publish();
  io_ = core::startThread(
      {"arcos-io", options_.io_cpu, options_.io_priority}, [this](std::stop_token stop) { run(stop); }, &io_report_);
  if (!io_report_.warning.empty()) spdlog::warn("robot {}: I/O thread: {}", address_, io_report_.warning);
}

void ArcosRobot::disconnect() noexcept {
  if (io_.joinable()) {
    io_.request_stop();
    io_.join();
  }
  link_.reset();
}

namespace {

constexpr std::uint64_t kKindShift = 62;
constexpr std::uint64_t kLatchedBit = std::uint64_t{1} << 61;
constexpr int kABits = 30;
constexpr int kBBits = 31;
constexpr double kLinearUnit = 1e-5;   // m/s per count
constexpr double kAngularUnit = 1e-6;  // rad/s per count
static_assert(std::atomic<std::uint64_t>::is_always_lock_free, "the motion word must be a lock-free atomic");

std::uint64_t field(double value, double unit, int bits) noexcept {
  const double limit = static_cast<double>((std::int64_t{1} << (bits - 1)) - 1);
  const double q = std::clamp(std::round(value / unit), -limit, limit);
  return static_cast<std::uint64_t>(static_cast<std::int64_t>(q)) & ((std::uint64_t{1} << bits) - 1);
}

double unfield(std::uint64_t raw, double unit, int bits) noexcept {
  const std::uint64_t mask = (std::uint64_t{1} << bits) - 1;
  std::int64_t v = static_cast<std::int64_t>(raw & mask);
  if (v & (std::int64_t{1} << (bits - 1))) v -= std::int64_t{1} << bits;  // sign-extend
  return static_cast<double>(v) * unit;
}

}  // namespace

std::uint64_t ArcosRobot::pack(const Motion& m) noexcept {
  const double b_unit = m.kind == Motion::Kind::kVelocity ? kAngularUnit : kLinearUnit;
  return (static_cast<std::uint64_t>(m.kind) << kKindShift) | (m.latched ? kLatchedBit : 0) |
         (field(m.a, kLinearUnit, kABits) << kBBits) | field(m.b, b_unit, kBBits);
}

ArcosRobot::Motion ArcosRobot::unpack(std::uint64_t word) noexcept {
  Motion m;
  m.kind = static_cast<Motion::Kind>(word >> kKindShift);
  m.latched = (word & kLatchedBit) != 0;
  const double b_unit = m.kind == Motion::Kind::kVelocity ? kAngularUnit : kLinearUnit;
  m.a = unfield(word >> kBBits, kLinearUnit, kABits);
  m.b = unfield(word, b_unit, kBBits);
  return m;
}

bool ArcosRobot::latched() const noexcept {
  return (motion_.load(std::memory_order_acquire) & kLatchedBit) != 0;
}

bool ArcosRobot::publishMotion(Motion::Kind kind, double a, double b) noexcept {
  Motion m;
  m.kind = kind;
  m.a = a;
  m.b = b;
  const std::uint64_t next = pack(m);
  std::uint64_t word = motion_.load(std::memory_order_acquire);
  do {
    // A latched word is only replaced by enableMotors(true): a setpoint computed before the
    // e-stop that arrives after it fails here instead of overwriting the stop.
    if (word & kLatchedBit) return false;
  } while (!motion_.compare_exchange_weak(word, next, std::memory_order_acq_rel, std::memory_order_acquire));
  motion_generation_.fetch_add(1, std::memory_order_release);
  return true;
}

void ArcosRobot::command(core::VelocityCommand cmd) noexcept {
  if (!std::isfinite(cmd.v) || !std::isfinite(cmd.omega)) cmd = {};  // doubt ends in a stop
  if (!publishMotion(Motion::Kind::kVelocity, cmd.v, cmd.omega)) refused_.fetch_add(1, std::memory_order_relaxed);
}

void ArcosRobot::commandWheels(double left, double right) noexcept {
  if (!std::isfinite(left) || !std::isfinite(right)) left = right = 0.0;
  if (!publishMotion(Motion::Kind::kWheels, left, right)) refused_.fetch_add(1, std::memory_order_relaxed);
}

// Latched: the setpoint is zero already.
void ArcosRobot::stop() noexcept {
  (void)publishMotion(Motion::Kind::kVelocity, 0.0, 0.0);
}

void ArcosRobot::emergencyStop() noexcept {
  // The I/O thread's request bit first: E_STOP goes out on its next pass whatever happens
  // to the rest of this call.
  requests_.fetch_or(kRequestEStop, std::memory_order_acq_rel);
  Motion zero;
  zero.kind = Motion::Kind::kVelocity;
  zero.latched = true;
  motion_.store(pack(zero), std::memory_order_release);
  motion_generation_.fetch_add(1, std::memory_order_release);
}

void ArcosRobot::enableMotors(bool on) noexcept {
  if (on) {
    // Clears the e-stop latch with a zero setpoint: the robot stays still until the next
    // command, whatever was asked before the stop.
    Motion zero;
    zero.kind = Motion::Kind::kVelocity;
    std::uint64_t word = motion_.load(std::memory_order_acquire);
    while ((word & kLatchedBit) != 0 &&
           !motion_.compare_exchange_weak(word, pack(zero), std::memory_order_acq_rel, std::memory_order_acquire)) {
    }
    motion_generation_.fetch_add(1, std::memory_order_release);
    requests_.fetch_or(kRequestMotorsOn, std::memory_order_acq_rel);
  } else {
    stop();
    requests_.fetch_or(kRequestMotorsOff, std::memory_order_acq_rel);
  }
}

RobotIdentity ArcosRobot::identity() const {
  const Identity id = identity_.load();
  return {id.name.data(), id.robot_class.data(), id.subclass.data(), model_.known};
}

bool ArcosRobot::sendMotion(const Motion& m) noexcept {
  bool ok = true;
  if (m.kind == Motion::Kind::kNone) {
    ok = send(encodePacket(command::kPulse));
  } else if (m.kind == Motion::Kind::kWheels || options_.use_vel2) {
    double left = m.a;
    double right = m.b;
    if (m.kind == Motion::Kind::kVelocity) {
      const double half = 0.5 * m.b * model_.trackWidth();
      left = m.a - half;
      right = m.a + half;
    }
    ok = send(encodePacket(command::kVel2, vel2Argument(left, right, model_)));
  } else {
    ok = send(encodePacket(command::kVel, velocityArgument(m.a, model_)));
    ok = send(encodePacket(command::kRVel, rotVelocityArgument(m.b, model_))) && ok;
  }
  st_.command_time = core::now();
  return ok;
}

void ArcosRobot::handlePacket(const Packet& packet, core::Timestamp t) {
  if (!packet_type::isStandardSip(packet.type)) return;  // CONFIG replies and others: not used
  const std::optional<Sip> sip = parseSip(packet);
  if (!sip) {
    ++st_.malformed_sips;
    return;
  }
  last_sip_ = t;
  st_.sip_time = t;
  ++st_.sips;
  st_.pose = odometry_.update(*sip);
  const SipVelocities vel = sipVelocities(*sip, model_);
  st_.v = vel.v;
  st_.omega = vel.omega;
  st_.left_wheel = vel.left;
  st_.right_wheel = vel.right;
  st_.battery_v = sip->tail_fields >= 2 && sip->battery_x10 != 0 ? sip->battery_x10 / 10.0
                                                                 : sip->battery_decivolts / 10.0;
  st_.motors_enabled = sip->motorsEnabled();
  st_.left_stall = sip->leftStall();
  st_.right_stall = sip->rightStall();
  st_.front_bumpers = sip->frontBumpers();
  st_.rear_bumpers = sip->rearBumpers();
  st_.malformed_sonar += sip->sonar_dropped;
  for (std::size_t i = 0; i < sip->sonar_count; ++i) {
    const SonarReading& r = sip->sonar[i];
    if (r.index < kStateSonar && r.index < static_cast<std::size_t>(model_.sonar_count)) {
      st_.sonar_m[r.index] = r.range * model_.range_conv_mm / 1000.0;
      st_.sonar_seen |= 1u << r.index;
      st_.sonar_time[r.index] = t;
    } else {
      ++st_.malformed_sonar;
    }
  }
}

void ArcosRobot::publish() noexcept {
  const DecoderCounters& c = decoder_.counters();
  st_.bad_packets = c.badPackets();
  st_.garbage_bytes = c.garbage_bytes;
  st_.estop_latched = latched();
  state_.store(st_);
}

void ArcosRobot::markLost(const std::string& reason) noexcept {
  st_.link = LinkState::kLost;
  setReason(st_, reason);
  publish();
  spdlog::warn("robot {}: link lost: {}", address_, reason);
}

// One pass of the connected loop; false once the link is lost.
bool ArcosRobot::serviceLink(std::stop_token& stop) {
  const std::uint32_t req = requests_.exchange(0, std::memory_order_acq_rel);
  // A stop that could not be written (write timeout, partial write) is asked again on the
  // next pass rather than lost with its request bit.
  if (req & kRequestEStop) {
    const bool estop_sent = send(encodePacket(command::kEStop));
    if (!send(encodePacket(command::kEnable, std::int16_t{0})) || !estop_sent) {
      requests_.fetch_or(kRequestEStop, std::memory_order_acq_rel);
    }
  }
  if ((req & kRequestMotorsOff) && !send(encodePacket(command::kEnable, std::int16_t{0}))) {
    requests_.fetch_or(kRequestMotorsOff, std::memory_order_acq_rel);
  }
  if ((req & kRequestMotorsOn) && !latched()) {
    (void)send(encodePacket(command::kEnable, std::int16_t{1}));
  }
  const core::Timestamp t = core::now();
  if (motion_generation_.load(std::memory_order_acquire) != sent_generation_ ||
      t - last_command_sent_ >= options_.command_period) {
    // The generation before the word: a change between the two loads is sent again next pass.
    sent_generation_ = motion_generation_.load(std::memory_order_acquire);
    Motion m = unpack(motion_.load(std::memory_order_acquire));
    if (m.latched) m.kind = Motion::Kind::kNone;  // PULSE only
    last_command_sent_ = t;
    (void)sendMotion(m);
  }
  std::uint8_t buf[512];
  const IoResult r = link_->read(buf, kPollSlice);
  const core::Timestamp rx = core::now();
  if (r.status == IoStatus::kOk) {
    const std::uint64_t before = st_.sips;
    decoder_.feed({buf, r.bytes}, [&](const Packet& p) { handlePacket(p, rx); });
    if (st_.sips != before) publish();
  } else if (r.status == IoStatus::kClosed || r.status == IoStatus::kError) {
    markLost(r.status == IoStatus::kClosed ? "connection closed by the robot side"
                                           : std::string("read failed: ") + std::strerror(r.error));
    return false;
  }
  if (rx - last_sip_ > options_.link_timeout) {
    markLost("no SIP for " + std::to_string(toMs(rx - last_sip_)) + " ms (link_timeout " +
             std::to_string(toMs(options_.link_timeout)) + " ms)");
    return false;
  }
  (void)stop;
  return true;
}

void ArcosRobot::shutdownLink() noexcept {
  if (!link_) return;
  // Clean disconnect: zero velocity, motors off, close the session.
  (void)send(encodePacket(command::kVel, std::int16_t{0}));
  (void)send(encodePacket(command::kRVel, std::int16_t{0}));
  (void)send(encodePacket(command::kEnable, std::int16_t{0}));
  (void)send(encodePacket(command::kClose));
  link_.reset();
}

void ArcosRobot::run(std::stop_token stop) {
  while (!stop.stop_requested()) {
    if (st_.link == LinkState::kConnected) {
      if (!serviceLink(stop)) {
        // The SIPs stopped, but commands may still get through: ask for zero velocity
        // before letting go, rather than leave the last command to the robot's watchdog.
        const Frame vel = encodePacket(command::kVel, std::int16_t{0});
        const Frame rvel = encodePacket(command::kRVel, std::int16_t{0});
        (void)link_->write(vel.view(), std::chrono::milliseconds(20));
        (void)link_->write(rvel.view(), std::chrono::milliseconds(20));
        link_.reset();
      }
      continue;
    }
    if (options_.reconnect == ReconnectPolicy::kNever) break;
    // Lost and told to reconnect: wait, reopen, handshake again.
    const core::Timestamp resume = core::now() + options_.reconnect_delay;
    while (!stop.stop_requested() && core::now() < resume) core::sleepUntil(core::now() + kPollSlice);
    if (stop.stop_requested()) break;
    try {
      link_ = openLink();
      Identity id;
      ModelParams model;
      const std::string failure = handshake(*link_, id, model);
      if (failure.empty() && model.subclass != model_.subclass) {
        // Another robot answered on the same address: its odometry and units are not
        // the ones this session started with, so do not drive it blind.
        link_.reset();
        setReason(st_, "reconnect refused: the robot now reports subclass '" + model.subclass + "', was '" +
                           model_.subclass + "'");
        publish();
      } else if (failure.empty()) {
        identity_.store(id);
        ++st_.reconnects;
        st_.link = LinkState::kConnected;
        setReason(st_, "");
        handlePacket(first_sip_, core::now());
        last_command_sent_ = core::Timestamp{};
        publish();
        spdlog::info("robot {}: reconnected", address_);
      } else {
        link_.reset();
        setReason(st_, "reconnect failed: " + failure);
        publish();
      }
    } catch (const std::exception& e) {
      link_.reset();
      setReason(st_, std::string("reconnect failed: ") + e.what());
      publish();
    }
  }
  if (st_.link == LinkState::kConnected) {
    shutdownLink();
    st_.link = LinkState::kDisconnected;
    setReason(st_, "disconnected by the host");
    publish();
  }
}

}  // namespace linenav::pioneer
