// SPDX-License-Identifier: MIT
// The simulated devices' registration; see simulated.hpp.
#include "linenav/drivers/devices/simulated.hpp"

#include "linenav/drivers/sim/camera/sim_camera.hpp"
#include "linenav/drivers/sim/pioneer/open_robot.hpp"
#include "linenav/drivers/sim/pioneer/sim_bench.hpp"
#include "linenav/drivers/sim/pure_pursuit.hpp"
#include "linenav/drivers/sim/world.hpp"

namespace linenav::devices {

namespace {

// Shared by the simulated devices of one set: the world and the robot, once opened.
class Simulation final : public SimulationControl {
 public:
  [[nodiscard]] std::string world() const override { return world_ ? world_->name : std::string(); }
  [[nodiscard]] std::optional<SimulatedRobotTruth> robotTruth() const override {
    if (robot_ == nullptr) return std::nullopt;
    const sim::SimTruth t = robot_->simulator().truth();
    SimulatedRobotTruth out;
    out.pose = t.pose;
    out.velocity = t.velocity;
    out.commanded = t.commanded;
    out.motors_enabled = t.motors_enabled;
    out.estops = t.estops;
    out.commands = t.commands;
    out.estop_received = t.estop_received;
    return out;
  }
  void describe(camera::RecordingMeta& meta) const override {
    if (!world_) return;
    meta.world = world_->name;
    const sim::CameraMount mount;  // what the simulated camera renders with
    meta.camera_height = mount.height;
    meta.camera_delta = mount.delta;
    meta.camera_tilt = mount.tilt;
  }

  // The world a sim:WORLD address names, loaded once.
  const sim::WorldDesc& loadWorld(const std::string& name) {
    const std::string wanted = name.empty() ? "corridor" : name;
    if (!world_ || wanted_ != wanted) {
      world_ = sim::loadWorld(sim::findWorld(wanted));
      wanted_ = wanted;
    }
    return *world_;
  }
  [[nodiscard]] const std::optional<sim::WorldDesc>& loadedWorld() const noexcept { return world_; }
  sim::SimulatedRobot* robot_ = nullptr;

 private:
  std::optional<sim::WorldDesc> world_;
  std::string wanted_;
};

Simulation& simulationOf(OpenContext& context) {
  if (!context.simulation) context.simulation = std::make_shared<Simulation>();
  auto* s = dynamic_cast<Simulation*>(context.simulation.get());
  if (s == nullptr) throw DeviceError("simulated devices mixed with another simulation");
  return *s;
}

// The world of the set's camera when it is a sim: camera.
std::optional<std::string> simWorldName(const std::string& camera_uri) {
  if (camera_uri.rfind("sim:", 0) != 0) return std::nullopt;
  return camera_uri.substr(4);
}

std::string checkWorld(const std::string& uri) {
  try {
    (void)sim::loadWorld(sim::findWorld(uri.size() > 4 ? uri.substr(4) : "corridor"));
  } catch (const std::exception& e) {
    return e.what();
  }
  return {};
}

sim::SimCameraOptions cameraOptionsFor(const camera::OpenOptions& options) {
  sim::SimCameraOptions o;
  o.fps = options.fps;
  o.intrinsics = sim::defaultIntrinsics();
  if (options.width != o.intrinsics.width || options.height != o.intrinsics.height) {
    // The same field of view at another resolution.
    const double s = static_cast<double>(options.width) / o.intrinsics.width;
    o.intrinsics.width = options.width;
    o.intrinsics.height = options.height;
    o.intrinsics.fx *= s;
    o.intrinsics.fy *= s;
    o.intrinsics.cx = (options.width - 1) / 2.0;
    o.intrinsics.cy = (options.height - 1) / 2.0;
  }
  return o;
}

}  // namespace

void addSimulatedDevices(DeviceRegistry& registry, const SimulationOptions& options) {
  registry.addCamera(
      "sim", {"sim:WORLD", checkWorld, [](const std::string& uri, const camera::OpenOptions& o, OpenContext& context) {
                Simulation& s = simulationOf(context);
                const sim::WorldDesc& world = s.loadWorld(uri.substr(4));
                if (s.robot_ != nullptr) return sim::cameraFollowing(world, *s.robot_, cameraOptionsFor(o));
                // No simulated robot to follow: the view from the path's start.
                const core::Pose2 start = sim::Path(world.path.waypoints).start();
                const sim::PoseSample still{start, {}, start, 0.0};
                return std::unique_ptr<camera::Camera>(std::make_unique<sim::SimCamera>(
                    world, [still] { return still; }, cameraOptionsFor(o)));
              }});
  registry.addRobot("sim", {"sim:",
                            [](const std::string& address) {
                              return address == "sim:" ? std::string() : std::string("the simulated robot is sim:");
                            },
                            [options](const std::string&, pioneer::ArcosOptions arcos, OpenContext& context) {
                              Simulation& s = simulationOf(context);
                              sim::SimPioneerOptions p = options.pioneer;
                              if (options.start) {
                                p.start = *options.start;
                              } else if (const auto world = simWorldName(context.camera_uri)) {
                                p = sim::pioneerAtPathStart(s.loadWorld(*world), p);
                              }
                              // The simulated controller is hardware of its own: it runs at the
                              // driver's I/O priority, above the stages, so a stage that reads its
                              // ground truth never preempts its writer.
                              if (!p.fifo_priority) p.fifo_priority = arcos.io_priority;
                              auto robot = std::make_unique<sim::SimulatedRobot>(std::move(p), std::move(arcos));
                              s.robot_ = robot.get();
                              return std::unique_ptr<pioneer::Robot>(std::move(robot));
                            }});
  registry.addTeachDriver(
      "path", [lookahead = options.teach_lookahead](const core::DaemonConfig&, OpenContext& context) -> TeachDriver {
        auto* s = dynamic_cast<Simulation*>(context.simulation.get());
        if (s == nullptr || s->robot_ == nullptr || !s->loadedWorld()) {
          throw DeviceError(
              "teach.driver = path drives the simulated world's path: needs robot.port = sim: and camera.uri = "
              "sim:WORLD");
        }
        auto path = std::make_shared<sim::Path>(s->loadedWorld()->path.waypoints);
        const sim::PathDesc speeds = s->loadedWorld()->path;
        const sim::SimulatedPioneer* simulator = &s->robot_->simulator();
        return [path, speeds, simulator, lookahead](core::Timestamp) {
          return sim::pursue(*path, speeds, simulator->truth().pose, lookahead);
        };
      });
}

DeviceRegistry allDevices(const SimulationOptions& options) {
  DeviceRegistry r = realDevices();
  addSimulatedDevices(r, options);
  return r;
}

sim::SimulatedPioneer* simulatedPioneer(const SimulationControl* simulation) {
  const auto* s = dynamic_cast<const Simulation*>(simulation);
  return (s == nullptr || s->robot_ == nullptr) ? nullptr : &s->robot_->simulator();
}

}  // namespace linenav::devices
