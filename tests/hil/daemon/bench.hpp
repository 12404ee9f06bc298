// SPDX-License-Identifier: MIT
// The daemon on the hardware-in-the-loop bench, in-process: pipeline::Daemon with the
// simulated Pioneer on its pty driven by the real ArcosRobot driver, the simulated camera
// rendering the room from the robot's true pose (behind a camera that can be made to fail),
// the control socket on a temporary path, and a map of the room taught offline once per
// binary. Shared by the fault tests and the threaded closed-loop tests.
#pragma once

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "linenav/core/config.hpp"
#include "linenav/drivers/devices/simulated.hpp"
#include "linenav/drivers/pioneer/codec.hpp"
#include "linenav/pipeline/map/map_store.hpp"
#include "linenav/pipeline/map/sim_loop/closed_loop.hpp"
#include "linenav/pipeline/runtime/control_socket.hpp"
#include "linenav/pipeline/runtime/daemon.hpp"

namespace linenav::bench {

namespace fs = std::filesystem;

// A camera that can stop delivering or start showing a blank (unknown) scene.
class FaultyCamera final : public camera::Camera {
 public:
  enum class Mode { normal, silent, blank };
  explicit FaultyCamera(std::unique_ptr<camera::Camera> inner) : inner_(std::move(inner)) {}
  void setMode(Mode m) noexcept { mode_.store(m, std::memory_order_release); }

  camera::GrabResult grab(cv::Mat& out, core::Duration timeout) override {
    const Mode m = mode_.load(std::memory_order_acquire);
    if (m == Mode::silent) {
      core::sleepUntil(core::now() + timeout);
      return {};  // Timeout
    }
    camera::GrabResult r = inner_->grab(out, timeout);
    if (m == Mode::blank && r.ok()) out.setTo(cv::Scalar(128));
    return r;
  }
  void start() override { inner_->start(); }
  void stop() noexcept override { inner_->stop(); }
  const core::Intrinsics& intrinsics() const override { return inner_->intrinsics(); }
  std::string describe() const override { return "faulty(" + inner_->describe() + ")"; }

 private:
  std::unique_ptr<camera::Camera> inner_;
  std::atomic<Mode> mode_{Mode::normal};
};

inline fs::path tempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("linenav-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// The map of `world` taught offline (sim_loop::teach at the paper's 6 fps), saved once.
struct TaughtMap {
  std::string dir;
  sim::Path reference;
  double length_m = 0.0;
};
// With LINENAV_HIL_ROOM_MAP defined (the fault tests), the room's map is the one the ctest
// fixture hil.room_map taught into that directory, loaded rather than taught again.
inline const TaughtMap& taughtMap(const std::string& world) {
  static const TaughtMap m = [&world] {
    TaughtMap t;
#ifdef LINENAV_HIL_ROOM_MAP
    if (world == "room" && fs::exists(fs::path(LINENAV_HIL_ROOM_MAP) / "map.yaml")) {
      t.dir = LINENAV_HIL_ROOM_MAP;
      std::printf("[bench] room map from the fixture: %s\n", t.dir.c_str());
      return t;
    }
#endif
    const sim::WorldDesc w = sim::loadWorld(sim::findWorld(world));
    sim_loop::TeachOptions o;
    o.builder.keep_images = false;
    const core::Timestamp t0 = core::now();
    const sim_loop::TeachResult r = sim_loop::teach(w, sim::defaultIntrinsics(), sim::CameraMount{}, o);
    t.dir = (tempDir("map-" + world) / "map").string();
    map::saveMap(r.map, t.dir, map::SaveOptions{false});
    t.reference = sim_loop::referencePath(r.trajectory);
    t.length_m = r.length_m;
    std::printf("[bench] %s map: %zu key images over %.1f m, taught in %.1f s\n", world.c_str(), r.map.size(),
                r.length_m, core::toSeconds(core::now() - t0));
    return t;
  }();
  return m;
}

struct BenchOptions {
  std::string world = "room";
  // Poor frames in a row that mean "lost": 3 (100 ms at 30 fps) so that a loss is acted on
  // within the deadline; the closed-loop runs keep the default 10 of the offline loop.
  int lost_after_frames = 3;
  // The fault bench's tight robot link and stall timings (see Bench); false keeps the
  // config defaults (SIPs every 100 ms, link timeout 0.5 s, stall 0.5 s).
  bool tight_timing = true;
  // Instead: the safety timeouts of the shipped conf/linenavd.yaml (robot command period and
  // link timeout, stall, camera loss, deadline, misses, loss latch, lost_after_frames), with
  // the simulated Pioneer's SIPs at the real one's 100 ms.
  bool shipped_timing = false;
  std::string extra_yaml;  // appended to the bench config (sections not set above)
  std::optional<core::Pose2> start;  // of the simulated robot; default the path start
};

// One daemon on the bench. The config is the simulated one with the safety timings a
// 167 ms deadline needs: SIPs every 50 ms and a 120 ms link timeout (a link loss is acted
// on within the deadline), a stall limit of 350 ms (below the 500 ms stall to detect; the
// default 0.5 s cannot tell a 500 ms stall from a slow frame), camera lost after 0.5 s.
struct Bench {
  fs::path dir;
  core::DaemonConfig config;
  sim::SimulatedPioneer* simulated = nullptr;
  FaultyCamera* camera = nullptr;
  std::unique_ptr<pipeline::Daemon> daemon;
  std::unique_ptr<pipeline::ControlServer> server;

  explicit Bench(const std::string& name, const BenchOptions& o = {}, std::optional<fs::path> state_dir = {}) {
    dir = tempDir(name);
    const bool tight = o.tight_timing && !o.shipped_timing;
    std::string robot_timing = tight ? ", command_period_s: 0.05, link_timeout_s: 0.12" : "";
    std::string pipeline_timing = tight ? "stall_s: 0.35, " : "";
    std::string camera_lost = "0.5";
    int lost_after_frames = o.lost_after_frames;
    if (o.shipped_timing) {
      const core::DaemonConfig shipped = core::loadConfig("conf/linenavd.yaml");
      const auto num = [](double v) { return YAML::Node(v).as<std::string>(); };
      robot_timing = ", command_period_s: " + num(shipped.robot.command_period_s) +
                     ", link_timeout_s: " + num(shipped.robot.link_timeout_s);
      pipeline_timing = "stall_s: " + num(shipped.pipeline.stall_s) +
                        ", deadline_s: " + num(shipped.pipeline.deadline_s) +
                        ", max_consecutive_misses: " + std::to_string(shipped.pipeline.max_consecutive_misses) +
                        ", lost_latch_s: " + num(shipped.pipeline.lost_latch_s) +
                        ", watchdog_hz: " + num(shipped.pipeline.watchdog_hz) + ", ";
      camera_lost = num(shipped.camera.lost_after_s);
      lost_after_frames = shipped.navigation.lost_after_frames;
    }
    const std::string robot = "robot: {port: \"sim:\"" + robot_timing + ", io_thread: {cpu: 1, priority: 85}}\n";
    // The stages pinned and SCHED_FIFO as in the shipped conf/linenavd.yaml (where that is
    // refused they run at normal priority with a warning).
    const std::string threads =
        "threads: {acquire: {cpu: 0, priority: 60}, extract: {cpu: 0, priority: 50}, match: {cpu: 1, priority: 50}, "
        "control: {cpu: 1, priority: 70}, watchdog: {cpu: 1, priority: 80}}";
    const std::string pipeline = "pipeline: {lock_memory: false, " + pipeline_timing + threads + "}\n";
    const std::string yaml = "camera: {uri: \"sim:" + o.world + "\", fps: 30, lost_after_s: " + camera_lost + "}\n" +
                             robot + "navigation: {lost_after_frames: " + std::to_string(lost_after_frames) + "}\n" +
                             "control: {lambda: 1.5}\n" + pipeline + "status: {socket: \"" +
                             (dir / "ctl.sock").string() + "\"}\n" + "state: {dir: \"" +
                             (state_dir ? *state_dir : dir / "state").string() + "\"}\n" + "teach: {driver: path}\n" +
                             "log: {sink: console, async: false, level: warn}\n" + "access: {path_roots: \"" +
                             fs::temp_directory_path().string() + "\"}\n" + o.extra_yaml;
    config = core::parseConfig(yaml, name + ".yaml");
    sim::SimPioneerOptions so;
    if (tight) so.sip_period = std::chrono::milliseconds(50);
    // Above the pipeline's stages: the robot's controller is hardware of its own.
    so.fifo_priority = 85;
    devices::SimulationOptions sim_options;
    sim_options.pioneer = so;
    sim_options.start = o.start;
    pipeline::DaemonDevices devices = devices::openDevices(config, devices::allDevices(sim_options));
    simulated = devices::simulatedPioneer(devices.simulation.get());
    if (simulated == nullptr) throw std::logic_error("the bench's robot is not the simulated Pioneer");
    auto faulty = std::make_unique<FaultyCamera>(std::move(devices.camera));
    camera = faulty.get();
    devices.camera = std::move(faulty);
    daemon = std::make_unique<pipeline::Daemon>(config, std::move(devices));
    server = std::make_unique<pipeline::ControlServer>(
        config.status.socket,
        [this](const nlohmann::json& req, const pipeline::Peer& peer) { return daemon->handle(req, peer); },
        pipeline::controlServerOptions(config, daemon->access()));
    daemon->setServerStats([this] { return server->stats(); });
  }
  ~Bench() {
    daemon->setServerStats({});
    server.reset();
    daemon.reset();
    std::error_code ec;
    fs::remove_all(dir, ec);
  }

  [[nodiscard]] sim::SimulatedPioneer& sim() { return *simulated; }
  [[nodiscard]] nlohmann::json statusJson() const {
    return pipeline::requestOnce(config.status.socket, {{"cmd", "status"}}).at("status");
  }
  [[nodiscard]] double deadlineMs() const { return config.pipeline.deadline_s * 1000.0; }
};

// The first command the simulated robot received at or after t0 that brings it to zero
// velocity (a zero setpoint, motors off) or is an E_STOP; waits up to `wait`.
struct WireStop {
  double ms = 0.0;  // after t0
  std::string what;
};
inline std::optional<WireStop> firstStopAfter(const sim::SimulatedPioneer& s, core::Timestamp t0,
                                              core::Duration wait) {
  namespace cmd = pioneer::command;
  const core::Timestamp until = core::now() + wait;
  while (core::now() < until) {
    for (const sim::ReceivedCommand& c : s.receivedCommands()) {
      if (c.time < t0) continue;
      const bool motion = c.id == cmd::kVel || c.id == cmd::kRVel || c.id == cmd::kVel2 || c.id == cmd::kStop;
      std::string what;
      if (c.id == cmd::kEStop) {
        what = "E_STOP";
      } else if (c.id == cmd::kEnable && c.value == 0) {
        what = "ENABLE 0";
      } else if (motion && c.target.v == 0.0 && c.target.omega == 0.0) {
        what = "zero velocity";
      }
      if (!what.empty()) return WireStop{core::toSeconds(c.time - t0) * 1000.0, what};
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return std::nullopt;
}

// Waits until `pred()` or the timeout; returns whether it held.
template <typename Pred>
bool waitFor(Pred pred, core::Duration timeout, core::Duration poll = std::chrono::milliseconds(20)) {
  const core::Timestamp until = core::now() + timeout;
  while (core::now() < until) {
    if (pred()) return true;
    std::this_thread::sleep_for(poll);
  }
  return pred();
}

}  // namespace linenav::bench
