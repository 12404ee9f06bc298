// SPDX-License-Identifier: MIT
// The simulated bench wiring; see sim_bench.hpp.
#include "linenav/drivers/sim/pioneer/sim_bench.hpp"

#include "linenav/drivers/pioneer/codec.hpp"
#include "linenav/drivers/pioneer/model.hpp"

namespace linenav::sim {

SimPioneerOptions pioneerAtPathStart(const WorldDesc& world, SimPioneerOptions options) {
  options.start = Path(world.path.waypoints).start();
  if (options.obstacles.empty()) options.obstacles = buildScene(world).obstacles;
  return options;
}

std::unique_ptr<camera::Camera> cameraFollowing(const WorldDesc& world, SimulatedRobot& robot,
                                                SimCameraOptions options) {
  const SimulatedPioneer* sim = &robot.simulator();
  auto camera = std::make_unique<SimCamera>(
      world,
      [sim] {
        const SimTruth t = sim->truth();
        return PoseSample{t.pose, t.velocity, t.pose, 0.0};
      },
      std::move(options));
  // The people standing in the world are seen as well as heard.
  camera->setPeopleSource({[sim] { return sim->peopleVersion(); }, [sim] { return sim->people(); }});
  return camera;
}

void WireLog::append(const WireWrite& w) noexcept {
  const std::size_t n = size_.load(std::memory_order_relaxed);
  if (n == writes_.size()) {
    overflow_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  writes_[n] = w;
  // release: the entry is complete before a reader sees it counted.
  size_.store(n + 1, std::memory_order_release);
}

pioneer::IoResult WireTap::write(std::span<const std::uint8_t> bytes, core::Duration timeout) noexcept {
  const core::Timestamp start = core::now();
  const pioneer::IoResult r = inner_->write(bytes, timeout);
  const core::Timestamp end = core::now();
  // The driver writes one whole frame per call; only motion commands are logged.
  pioneer::Packet packet;
  const pioneer::DecodeResult d = pioneer::decodePacket(bytes, packet);
  if (d.status != pioneer::DecodeStatus::kPacket) return r;
  const std::optional<pioneer::Command> c = pioneer::decodeCommand(packet);
  if (!c || c->argument != pioneer::Command::Argument::kInteger) return r;
  if (c->id != pioneer::command::kVel && c->id != pioneer::command::kRVel && c->id != pioneer::command::kVel2) return r;
  log_->append(WireWrite{start, end, c->id, static_cast<std::int16_t>(c->value), r.status == pioneer::IoStatus::kOk});
  return r;
}

SimBench::SimBench(const WorldDesc& world, const SimBenchOptions& options) {
  connect(options.keep_start ? options.pioneer : pioneerAtPathStart(world, options.pioneer), options.arcos,
          options.wire_log_capacity);
  camera_ = cameraFollowing(world, *robot_, options.camera);
}

SimBench::SimBench(const SimBenchOptions& options) {
  connect(options.pioneer, options.arcos, options.wire_log_capacity);
}

void SimBench::connect(SimPioneerOptions sim_options, pioneer::ArcosOptions arcos, std::size_t wire_log_capacity) {
  // The pty's name is known only once the simulated Pioneer exists, i.e. inside the robot's
  // constructor; connect() opens the transport later, through this shared slot.
  auto address = std::make_shared<std::string>();
  if (wire_log_capacity > 0) {
    wire_ = std::make_shared<WireLog>(wire_log_capacity);
    arcos.open = [address, wire = wire_, baud = arcos.baud, timeout = arcos.connect_timeout] {
      return std::make_unique<WireTap>(pioneer::openTransport(*address, baud, timeout), wire);
    };
  }
  robot_ = std::make_unique<SimulatedRobot>(std::move(sim_options), std::move(arcos));
  *address = robot_->simulator().address();
  robot_->connect();
  const pioneer::RobotIdentity id = robot_->identity();
  model_ = pioneer::modelFor(id.robot_class, id.subclass);
}

SimBench::~SimBench() {
  camera_.reset();
  robot_->disconnect();
}

}  // namespace linenav::sim
