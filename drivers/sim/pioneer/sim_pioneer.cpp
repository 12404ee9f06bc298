// SPDX-License-Identifier: MIT
// The simulated Pioneer's ARCOS server; see sim_pioneer.hpp.
#include "linenav/drivers/sim/pioneer/sim_pioneer.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <deque>
#include <mutex>
#include <random>
#include <stdexcept>

#include "linenav/core/thread.hpp"
#include "linenav/drivers/pioneer/codec.hpp"
#include "linenav/drivers/pioneer/model.hpp"
#include "linenav/drivers/pioneer/sip.hpp"

namespace linenav::sim {

namespace pio = linenav::pioneer;

namespace {

std::string errnoText() { return std::strerror(errno); }

void closeFd(int& fd) noexcept {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

// How far outside the body's outline a solid closes a bumper (its travel), m.
constexpr double kBumperReach = 0.01;
// How deep a bumper reaches into the outline from the front or rear edge, m.
constexpr double kBumperDepth = 0.06;
constexpr int kBumperSegments = 5;

// Whether segment a-b (robot frame) crosses the axis-aligned box, by Liang-Barsky clipping.
bool segmentCrossesBox(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double x0, double x1, double y0,
                       double y1) noexcept {
  double t0 = 0.0;
  double t1 = 1.0;
  const Eigen::Vector2d d = b - a;
  const double p[4] = {-d.x(), d.x(), -d.y(), d.y()};
  const double q[4] = {a.x() - x0, x1 - a.x(), a.y() - y0, y1 - a.y()};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0.0) {
      if (q[i] < 0.0) return false;
      continue;
    }
    const double t = q[i] / p[i];
    if (p[i] < 0.0) {
      t0 = std::max(t0, t);
    } else {
      t1 = std::min(t1, t);
    }
    if (t0 > t1) return false;
  }
  return true;
}

struct Bumpers {
  std::uint8_t front = 0;
  std::uint8_t rear = 0;
};

// The bumper segments of a robot of `model`'s body at `pose` that a solid touches.
Bumpers bumperContacts(const pio::ModelParams& model, const core::Pose2& pose, const std::vector<Segment2>& solids) {
  Bumpers out;
  const double c = std::cos(pose.theta);
  const double sn = std::sin(pose.theta);
  const double hw = model.width_m / 2.0;
  const double reach = std::hypot(std::max(model.length_front_m, model.length_rear_m), hw) + kBumperReach;
  const auto local = [&](const Eigen::Vector2d& w) {
    const double dx = w.x() - pose.x;
    const double dy = w.y() - pose.y;
    return Eigen::Vector2d(c * dx + sn * dy, -sn * dx + c * dy);
  };
  const double seg_w = (2.0 * hw + 2.0 * kBumperReach) / kBumperSegments;
  for (const Segment2& s : solids) {
    const Eigen::Vector2d a = local(s.a);
    const Eigen::Vector2d b = local(s.b);
    // Far from the body: cannot touch (the nearest point of the segment to the centre).
    const Eigen::Vector2d d = b - a;
    const double len2 = d.squaredNorm();
    const double t = len2 > 0.0 ? std::clamp(-a.dot(d) / len2, 0.0, 1.0) : 0.0;
    if ((a + t * d).norm() > reach) continue;
    for (int k = 0; k < kBumperSegments; ++k) {
      // Front: segment 0 at the left (+y); rear: segment 0 at the right (-y).
      const double front_y0 = hw + kBumperReach - (k + 1) * seg_w;
      const double rear_y0 = -hw - kBumperReach + k * seg_w;
      if (segmentCrossesBox(a, b, model.length_front_m - kBumperDepth, model.length_front_m + kBumperReach, front_y0,
                            front_y0 + seg_w)) {
        out.front |= static_cast<std::uint8_t>(1u << k);
      }
      if (segmentCrossesBox(a, b, -model.length_rear_m - kBumperReach, -model.length_rear_m + kBumperDepth, rear_y0,
                            rear_y0 + seg_w)) {
        out.rear |= static_cast<std::uint8_t>(1u << k);
      }
    }
  }
  return out;
}

}  // namespace

struct SimulatedPioneer::Impl {
  // Connection: a pty master, or a listening socket plus at most one client.
  int master = -1;
  int listener = -1;
  int client = -1;
  bool pty = false;

  pio::ModelParams model;
  pio::PacketDecoder decoder;
  Unicycle robot;
  SimTruth truth;
  core::Pose2 odom_origin;  // SETO moves the reported odometry origin here
  SonarModel sonar;
  core::Duration fire_period;
  core::Timestamp next_fire{};
  // Readings fired since the last SIP, in firing order (one per index).
  std::array<pio::SonarReading, pio::kMaxSonar> fired{};
  std::size_t fired_count = 0;
  std::vector<Segment2> heard;  // options.obstacles + the dynamic ones
  std::size_t static_obstacles = 0;
  std::mutex dynamic_mutex;  // guards dynamic, people, their segments and dynamic_changed; held only to swap
  std::vector<Segment2> dynamic;
  std::vector<BoxDesc> people;
  std::vector<Segment2> people_segments;  // boxSegments of each person
  bool dynamic_changed = false;
  core::VelocityCommand target;  // what VEL/RVEL/VEL2 asked for (kept while motors are off)
  std::mt19937 rng;
  std::mt19937 sonar_rng;  // its own stream: sonar noise does not shift the injected faults

  mutable std::mutex log_mutex;  // guards log only; the server appends, tests read
  std::deque<ReceivedCommand> log;

  struct Pending {
    pio::Frame frame;
    core::Timestamp due{};
  };
  std::array<Pending, 64> pending{};
  std::size_t pending_head = 0;
  std::size_t pending_count = 0;

  explicit Impl(const SimPioneerOptions& o)
      : model(pio::modelFor(o.robot_class, o.subclass)),
        robot(o.start, o.limits),
        sonar(model, o.sonar),
        fire_period(o.sonar.fire_period),
        heard(o.obstacles),
        static_obstacles(o.obstacles.size()),
        rng(o.seed),
        sonar_rng(o.seed + 0x50A4u) {
    truth.pose = o.start;
  }

  int fd() const noexcept { return pty ? master : client; }
};

std::vector<ReceivedCommand> SimulatedPioneer::receivedCommands() const {
  const std::lock_guard<std::mutex> lock(impl_->log_mutex);
  return {impl_->log.begin(), impl_->log.end()};
}

SimulatedPioneer::SimulatedPioneer(SimPioneerOptions options)
    : impl_(std::make_unique<Impl>(options)), options_(std::move(options)) {}

SimulatedPioneer::~SimulatedPioneer() {
  if (thread_.joinable()) {
    thread_.request_stop();
    thread_.join();
  }
  closeFd(impl_->client);
  closeFd(impl_->listener);
  closeFd(impl_->master);
  if (!link_.empty()) ::unlink(link_.c_str());
}

std::unique_ptr<SimulatedPioneer> SimulatedPioneer::onPty(const std::string& link, SimPioneerOptions options) {
  std::unique_ptr<SimulatedPioneer> sim(new SimulatedPioneer(std::move(options)));
  Impl& impl = *sim->impl_;
  impl.pty = true;
  impl.master = ::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (impl.master < 0) throw std::runtime_error("simulated Pioneer: posix_openpt: " + errnoText());
  if (::grantpt(impl.master) != 0 || ::unlockpt(impl.master) != 0) {
    throw std::runtime_error("simulated Pioneer: cannot unlock the pty: " + errnoText());
  }
  char name[128];
  if (::ptsname_r(impl.master, name, sizeof name) != 0) {
    throw std::runtime_error("simulated Pioneer: ptsname: " + errnoText());
  }
  sim->slave_path_ = name;
  // Raw mode on the slave before any host opens it: with the default ECHO the line
  // discipline would send the SIPs straight back as if the host had written them. The
  // settings stay with the pty while the master is open.
  const int slave = ::open(name, O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (slave < 0) throw std::runtime_error(std::string("simulated Pioneer: open ") + name + ": " + errnoText());
  termios tio{};
  ::tcgetattr(slave, &tio);
  ::cfmakeraw(&tio);
  ::tcsetattr(slave, TCSANOW, &tio);
  ::close(slave);
  sim->address_ = sim->slave_path_;
  if (!link.empty()) {
    struct stat st {};
    if (::lstat(link.c_str(), &st) == 0) {
      if (!S_ISLNK(st.st_mode)) {
        throw std::runtime_error("simulated Pioneer: " + link + " exists and is not a symlink; refusing to replace it");
      }
      ::unlink(link.c_str());
    }
    if (::symlink(name, link.c_str()) != 0) {
      throw std::runtime_error("simulated Pioneer: symlink " + link + " -> " + name + ": " + errnoText());
    }
    sim->link_ = link;
    sim->address_ = link;
  }
  sim->start();
  return sim;
}

std::unique_ptr<SimulatedPioneer> SimulatedPioneer::onTcp(const std::string& host, int port,
                                                          SimPioneerOptions options) {
  std::unique_ptr<SimulatedPioneer> sim(new SimulatedPioneer(std::move(options)));
  Impl& impl = *sim->impl_;
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  if (::inet_pton(AF_INET, host.c_str(), &addr.sin_addr) != 1) {
    throw std::runtime_error("simulated Pioneer: listen address '" + host + "' is not an IPv4 address");
  }
  impl.listener = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (impl.listener < 0) throw std::runtime_error("simulated Pioneer: socket: " + errnoText());
  const int one = 1;
  ::setsockopt(impl.listener, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (::bind(impl.listener, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    throw std::runtime_error("simulated Pioneer: cannot listen on tcp:" + host + ":" + std::to_string(port) + ": " +
                             errnoText());
  }
  if (::listen(impl.listener, 1) != 0) throw std::runtime_error("simulated Pioneer: listen: " + errnoText());
  socklen_t len = sizeof addr;
  ::getsockname(impl.listener, reinterpret_cast<sockaddr*>(&addr), &len);
  sim->port_ = ntohs(addr.sin_port);
  sim->address_ = "tcp:" + host + ":" + std::to_string(sim->port_);
  sim->start();
  return sim;
}

void SimulatedPioneer::setDynamicObstacles(std::vector<Segment2> obstacles) {
  const std::lock_guard<std::mutex> lock(impl_->dynamic_mutex);
  impl_->dynamic = std::move(obstacles);
  impl_->dynamic_changed = true;
}

void SimulatedPioneer::setPeople(std::vector<BoxDesc> people) {
  std::vector<Segment2> segments;
  for (BoxDesc& b : people) {
    if (b.texture.empty() || b.texture == BoxDesc{}.texture) b.texture = "person";
    const std::vector<Segment2> outline = boxSegments(b);
    segments.insert(segments.end(), outline.begin(), outline.end());
  }
  {
    const std::lock_guard<std::mutex> lock(impl_->dynamic_mutex);
    impl_->people = std::move(people);
    impl_->people_segments = std::move(segments);
    impl_->dynamic_changed = true;
  }
  people_version_.fetch_add(1, std::memory_order_acq_rel);
}

std::vector<BoxDesc> SimulatedPioneer::people() const {
  const std::lock_guard<std::mutex> lock(impl_->dynamic_mutex);
  return impl_->people;
}

void SimulatedPioneer::setByteDropProbability(double p) noexcept {
  drop_ppm_.store(static_cast<std::uint32_t>(std::clamp(p, 0.0, 1.0) * 1e6), std::memory_order_release);
}
void SimulatedPioneer::setByteCorruptProbability(double p) noexcept {
  corrupt_ppm_.store(static_cast<std::uint32_t>(std::clamp(p, 0.0, 1.0) * 1e6), std::memory_order_release);
}
void SimulatedPioneer::setSipDelay(core::Duration d) noexcept {
  sip_delay_ns_.store(d.count(), std::memory_order_release);
}

void SimulatedPioneer::start() {
  truth_.store(impl_->truth);
  thread_ = core::startThread({"sim-pioneer", std::nullopt, options_.fifo_priority}, [this](std::stop_token s) { run(s); });
}

namespace {

// Everything the server loop does with one session; kept out of the class so the loop
// below reads as the controller's cycle.
struct Server {
  SimulatedPioneer::Impl& s;
  const SimPioneerOptions& o;
  std::atomic<std::uint32_t>& drop_ppm;
  std::atomic<std::uint32_t>& corrupt_ppm;
  std::atomic<SonarFault>& sonar_fault;

  void send(const pio::Frame& f) {
    const int fd = s.fd();
    if (fd < 0) return;
    std::array<std::uint8_t, pio::kMaxFrame> out{};
    std::size_t n = 0;
    const std::uint32_t drop = drop_ppm.load(std::memory_order_acquire);
    const std::uint32_t corrupt = corrupt_ppm.load(std::memory_order_acquire);
    std::uniform_int_distribution<std::uint32_t> ppm(0, 999'999);
    std::uniform_int_distribution<int> bit(0, 7);
    for (std::size_t i = 0; i < f.size; ++i) {
      std::uint8_t b = f.bytes[i];
      if (drop != 0 && ppm(s.rng) < drop) {
        ++s.truth.bytes_dropped;
        continue;
      }
      if (corrupt != 0 && ppm(s.rng) < corrupt) {
        b ^= static_cast<std::uint8_t>(1u << bit(s.rng));
        ++s.truth.bytes_corrupted;
      }
      out[n++] = b;
    }
    // A full buffer (no host reading) loses the frame, as a serial line would.
    if (s.pty) {
      (void)::write(fd, out.data(), n);
    } else {
      (void)::send(fd, out.data(), n, MSG_NOSIGNAL | MSG_DONTWAIT);
    }
  }

  void applyTarget() {
    if (s.truth.motors_enabled) {
      s.robot.command(s.target);
    } else {
      s.robot.command({});
    }
  }

  void endSession() {
    s.truth.session = SessionState::kWaitSync0;
    s.target = {};
    s.truth.commanded = {};
    s.truth.motors_enabled = false;
    s.robot.command({});
    s.fired_count = 0;
  }

  // The solids set at run time join the world's.
  void takeDynamicObstacles() {
    const std::lock_guard<std::mutex> lock(s.dynamic_mutex);
    if (s.dynamic_changed) {
      s.heard.resize(s.static_obstacles);
      s.heard.insert(s.heard.end(), s.dynamic.begin(), s.dynamic.end());
      s.heard.insert(s.heard.end(), s.people_segments.begin(), s.people_segments.end());
      s.dynamic_changed = false;
    }
  }

  // The bumpers at the robot's true pose, into the ground truth.
  void senseBumpers() {
    takeDynamicObstacles();
    const Bumpers b = bumperContacts(s.model, s.robot.pose(), s.heard);
    s.truth.front_bumpers = b.front;
    s.truth.rear_bumpers = b.rear;
  }

  // Fires the transducers due by `t` (each array its next one per fire period) and keeps
  // their readings for the next SIP.
  void fireSonar(core::Timestamp t) {
    if (!s.truth.sonar_on || s.truth.session != SessionState::kOpen) {
      s.next_fire = t + s.fire_period;
      return;
    }
    takeDynamicObstacles();
    if (t - s.next_fire > 4 * s.fire_period) s.next_fire = t;  // fell behind: skip, do not burst
    const core::Pose2 pose = s.robot.pose();
    while (t >= s.next_fire) {
      s.next_fire += s.fire_period;
      const SonarModel::Firing f = s.sonar.fireNext();
      for (std::size_t k = 0; k < f.count; ++k) {
        const std::size_t i = f.index[k];
        const double r = s.sonar.measure(i, pose, s.heard, s.sonar_rng);
        const auto range =
            static_cast<std::uint16_t>(std::clamp(std::lround(r * 1000.0 / s.model.range_conv_mm), 0L, 65535L));
        std::size_t slot = 0;
        while (slot < s.fired_count && s.fired[slot].index != i) ++slot;
        if (slot == s.fired_count) {
          if (s.fired_count == s.fired.size()) continue;
          ++s.fired_count;
        }
        s.fired[slot] = {static_cast<std::uint8_t>(i), range};
      }
    }
  }

  void handle(const pio::Packet& p, core::Timestamp t) {
    const std::optional<pio::Command> c = pio::decodeCommand(p);
    if (!c) {
      ++s.truth.bad_packets;
      return;
    }
    SimTruth& tr = s.truth;
    if (tr.session != SessionState::kOpen) {
      // Before OPEN only the handshake means anything.
      if (c->id == pio::command::kSync0) {
        send(pio::encodePacket(pio::command::kSync0));
        tr.session = SessionState::kWaitSync1;
      } else if (c->id == pio::command::kSync1 && tr.session == SessionState::kWaitSync1) {
        send(pio::encodePacket(pio::command::kSync1));
        tr.session = SessionState::kWaitSync2;
      } else if (c->id == pio::command::kSync2 && tr.session == SessionState::kWaitSync2) {
        if (auto f = pio::encodeIdentity(o.name, o.robot_class, o.subclass)) send(*f);
        tr.session = SessionState::kWaitOpen;
      } else if (c->id == pio::command::kOpen && tr.session == SessionState::kWaitOpen) {
        tr.session = SessionState::kOpen;
        tr.motors_enabled = false;  // as on the robot: motors wait for ENABLE 1
        tr.sonar_on = true;         // and the sonar fire from the start
        s.fired_count = 0;
        tr.last_command_time = t;
        ++tr.sessions;
      }
      return;
    }
    ++tr.commands;
    tr.last_command_time = t;
    const int value = c->value;
    switch (c->id) {
      case pio::command::kPulse: break;
      case pio::command::kClose: endSession(); break;
      case pio::command::kEnable:
        tr.motors_enabled = value != 0;
        if (!tr.motors_enabled) {
          // Motors off forgets the setpoint: turning them on again must not resume it.
          s.robot.halt();
          s.target = {};
          tr.commanded = {};
        }
        applyTarget();
        break;
      case pio::command::kVel:
        s.target.v = pio::velocityFromArgument(value);
        tr.commanded = s.target;
        applyTarget();
        break;
      case pio::command::kRVel:
        s.target.omega = pio::rotVelocityFromArgument(value);
        tr.commanded = s.target;
        applyTarget();
        break;
      case pio::command::kVel2: {
        const pio::WheelSpeeds w = pio::wheelsFromVel2(value, s.model);
        s.target.v = 0.5 * (w.left + w.right);
        s.target.omega = (w.right - w.left) / s.model.trackWidth();
        tr.commanded = s.target;
        applyTarget();
        break;
      }
      case pio::command::kStop:
        s.target = {};
        tr.commanded = {};
        applyTarget();
        break;
      case pio::command::kEStop:
        s.target = {};
        tr.commanded = {};
        s.robot.halt();
        tr.estop_received = t;
        tr.estop_wheels_stopped = {};
        ++tr.estops;
        break;
      case pio::command::kSetO: s.odom_origin = s.robot.pose(); break;
      case pio::command::kSonar:
        tr.sonar_on = value != 0;
        if (!tr.sonar_on) s.fired_count = 0;
        break;
      case pio::command::kSonarCycle:
        if (value > 0 && value <= 1000) {
          s.fire_period = std::chrono::milliseconds(value);
        } else {
          ++tr.ignored_commands;
        }
        break;
      default: ++tr.ignored_commands; break;
    }
    const std::lock_guard<std::mutex> lock(s.log_mutex);
    if (s.log.size() >= SimulatedPioneer::kCommandLog) s.log.pop_front();
    s.log.push_back({t, c->id, value, s.target, tr.motors_enabled});
  }

  pio::Frame makeSip() {
    const core::Pose2 truth = s.robot.pose();
    // Odometry relative to the SETO origin.
    const double dx = truth.x - s.odom_origin.x;
    const double dy = truth.y - s.odom_origin.y;
    const double c = std::cos(-s.odom_origin.theta);
    const double sn = std::sin(-s.odom_origin.theta);
    const core::VelocityCommand vel = s.robot.velocity();
    const double half = 0.5 * vel.omega * s.model.trackWidth();
    pio::Sip sip;
    sip.type = (std::abs(vel.v) > 1e-6 || std::abs(vel.omega) > 1e-6) ? pio::packet_type::kSipMoving
                                                                       : pio::packet_type::kSipStopped;
    sip.x = pio::positionUnits(c * dx - sn * dy, s.model);
    sip.y = pio::positionUnits(sn * dx + c * dy, s.model);
    sip.heading = pio::headingUnits(truth.theta - s.odom_origin.theta, s.model);
    sip.left_velocity = static_cast<std::int16_t>(std::lround((vel.v - half) * 1000.0 / s.model.vel_conv_mm_s));
    sip.right_velocity = static_cast<std::int16_t>(std::lround((vel.v + half) * 1000.0 / s.model.vel_conv_mm_s));
    sip.battery_decivolts = static_cast<std::uint8_t>(std::clamp(std::lround(o.battery_v * 10.0), 0L, 255L));
    sip.flags = s.truth.motors_enabled ? 0x0001 : 0x0000;
    senseBumpers();
    sip.stall_bumpers =
        static_cast<std::uint16_t>(((s.truth.rear_bumpers & 0x7F) << 1) | ((s.truth.front_bumpers & 0x7F) << 9));
    const SonarFault fault = sonar_fault.load(std::memory_order_acquire);
    if (fault != SonarFault::kSilent) {
      std::uniform_int_distribution<int> any_index(0, 2 * static_cast<int>(s.sonar.count()));
      std::uniform_int_distribution<int> any_range(0, 65535);
      for (std::size_t k = 0; k < s.fired_count; ++k) {
        pio::SonarReading r = s.fired[k];
        if (fault == SonarFault::kGarbage) {
          r.index = static_cast<std::uint8_t>(any_index(s.rng));
          r.range = static_cast<std::uint16_t>(any_range(s.rng));
        }
        sip.sonar[sip.sonar_count++] = r;
      }
      s.truth.sonar_readings += s.fired_count;
    }
    s.fired_count = 0;
    sip.tail_fields = 5;
    sip.battery_x10 = static_cast<std::uint16_t>(std::lround(o.battery_v * 10.0));
    sip.rot_velocity_decideg = static_cast<std::int16_t>(std::lround(vel.omega * 180.0 / std::numbers::pi * 10.0));
    return pio::encodeSip(sip);
  }
};

}  // namespace

void SimulatedPioneer::run(std::stop_token stop) {
  Impl& s = *impl_;
  Server server{s, options_, drop_ppm_, corrupt_ppm_, sonar_fault_};
  core::Timestamp last_step = core::now();
  core::Timestamp next_sip = last_step + options_.sip_period;
  std::array<std::uint8_t, 512> buf{};
  while (!stop.stop_requested()) {
    const core::Timestamp now = core::now();
    const bool hang = hang_.load(std::memory_order_acquire);

    if (disconnect_.exchange(false, std::memory_order_acq_rel)) {
      if (s.pty) {
        closeFd(s.master);
      } else {
        closeFd(s.client);
      }
      server.endSession();
      s.decoder.reset();
      s.pending_count = 0;
    }

    // Accept a TCP host when there is none.
    if (!s.pty && s.client < 0 && s.listener >= 0) {
      const int c = ::accept4(s.listener, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (c >= 0) {
        const int one = 1;
        ::setsockopt(c, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
        s.client = c;
        s.decoder.reset();
        server.endSession();
      }
    }
    s.truth.host_connected = s.pty ? s.master >= 0 : s.client >= 0;

    // Wait for host bytes until the next physics step.
    const core::Timestamp wake = std::min(next_sip, now + options_.physics_step);
    const int fd = s.fd();
    if (fd >= 0 && !hang) {
      pollfd p{fd, POLLIN, 0};
      const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(wake - now).count();
      const int r = ::poll(&p, 1, static_cast<int>(std::max<long long>(ms, 0)));
      if (r > 0 && (p.revents & POLLIN)) {
        const ssize_t n = ::read(fd, buf.data(), buf.size());
        const core::Timestamp t = core::now();
        if (n > 0) {
          s.decoder.feed({buf.data(), static_cast<std::size_t>(n)}, [&](const pio::Packet& pk) { server.handle(pk, t); });
          s.truth.bad_packets = s.decoder.counters().badPackets();
        } else if (!s.pty && (n == 0 || (errno != EAGAIN && errno != EINTR))) {
          // The TCP host went away: stop the robot, wait for the next one.
          closeFd(s.client);
          server.endSession();
        }
      } else if (r > 0 && (p.revents & (POLLHUP | POLLERR))) {
        // pty with no slave open (no host): nothing to read until one opens it.
        if (!s.pty) {
          closeFd(s.client);
          server.endSession();
        }
        core::sleepUntil(wake);
      }
    } else {
      core::sleepUntil(wake);
    }

    // Physics, the controller's watchdog, and ground truth.
    const core::Timestamp t = core::now();
    SimTruth& tr = s.truth;
    if (tr.session == SessionState::kOpen && t - tr.last_command_time > options_.watchdog &&
        (s.target.v != 0.0 || s.target.omega != 0.0 || s.robot.velocity().v != 0.0 ||
         s.robot.velocity().omega != 0.0)) {
      // No command within the watchdog time: stop the wheels (decelerating, as ARCOS).
      s.target = {};
      s.robot.command({});
      tr.watchdog_tripped_at = t;
      ++tr.watchdog_trips;
    }
    s.robot.step(core::toSeconds(t - last_step));
    last_step = t;
    server.fireSonar(t);
    const core::VelocityCommand vel = s.robot.velocity();
    tr.pose = s.robot.pose();
    tr.velocity = vel;
    tr.left_wheel = vel.v - 0.5 * vel.omega * s.model.trackWidth();
    tr.right_wheel = vel.v + 0.5 * vel.omega * s.model.trackWidth();
    tr.time = t;
    if (tr.estop_received != core::Timestamp{} && tr.estop_wheels_stopped == core::Timestamp{} &&
        tr.left_wheel == 0.0 && tr.right_wheel == 0.0) {
      tr.estop_wheels_stopped = t;
    }

    // SIP cycle.
    if (t >= next_sip) {
      next_sip += options_.sip_period;
      if (next_sip < t) next_sip = t + options_.sip_period;  // fell behind: skip, do not burst
      if (tr.session == SessionState::kOpen && !hang && s.fd() >= 0) {
        const core::Duration delay(sip_delay_ns_.load(std::memory_order_acquire));
        const pio::Frame sip = server.makeSip();
        if (delay <= core::Duration::zero()) {
          server.send(sip);
          ++tr.sips_sent;
        } else if (s.pending_count < s.pending.size()) {
          s.pending[(s.pending_head + s.pending_count) % s.pending.size()] = {sip, t + delay};
          ++s.pending_count;
        }
      }
    }
    while (s.pending_count > 0 && s.pending[s.pending_head].due <= t) {
      if (!hang) {
        server.send(s.pending[s.pending_head].frame);
        ++tr.sips_sent;
      }
      s.pending_head = (s.pending_head + 1) % s.pending.size();
      --s.pending_count;
    }
    truth_.store(tr);
  }
  server.endSession();
}

}  // namespace linenav::sim
