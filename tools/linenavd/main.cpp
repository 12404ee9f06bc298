// linenavd: the navigation daemon. Loads and validates its configuration (a bad key stops
// it with a message naming the key), opens the camera and the robot named there, serves
// status and control on a Unix socket, and runs the repeat pipeline when told to (or at
// start when navigation.map is set). Under systemd it is Type=notify: READY=1 once serving,
// WATCHDOG=1 from the pipeline watchdog only while it judges the pipeline healthy.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>
#include <systemd/sd-daemon.h>

#include <atomic>
#include <csignal>
#include <iostream>
#include <memory>

#include "linenav/core/config.hpp"
#include "linenav/core/log.hpp"
#include "linenav/core/thread.hpp"
#include "linenav/drivers/camera/camera.hpp"
#include "linenav/drivers/camera/sim_camera.hpp"
#include "linenav/drivers/sim/pioneer/open_robot.hpp"
#include "linenav/drivers/sim/world.hpp"
#include "linenav/pipeline/map/navigator.hpp"
#include "linenav/pipeline/runtime/control_socket.hpp"
#include "linenav/pipeline/runtime/repeat_pipeline.hpp"

namespace {

std::atomic<bool> g_stop{false};

void onSignal(int) { g_stop.store(true); }

using linenav::pipeline::StatusSnapshot;
using nlohmann::json;

// Owns the devices and at most one running pipeline; every method runs on the control
// socket's thread or the main thread, never on a pipeline thread.
class Daemon {
 public:
  explicit Daemon(linenav::core::DaemonConfig config) : config_(std::move(config)) {
    // A simulated robot starts where the simulated world's taught path starts.
    linenav::sim::SimPioneerOptions sim_options;
    const auto uri = linenav::camera::parseCameraUri(config_.camera.uri);
    if (uri.scheme == "sim") {
      const auto world = linenav::sim::loadWorld(linenav::sim::findWorld(uri.target.empty() ? "corridor" : uri.target));
      sim_options.start = linenav::sim::Path(world.path.waypoints).start();
    }
    robot_ = linenav::sim::openRobot(config_.robot.port, {}, sim_options);
    robot_->connect();
    camera_ = openCamera();
    spdlog::info("camera {}", camera_->describe());
    const auto id = robot_->identity();
    spdlog::info("robot {} {} {} on {}", id.name, id.robot_class, id.subclass, config_.robot.port);
  }

  ~Daemon() {
    pipeline_.reset();
    robot_->disconnect();
  }

  json handle(const json& req) {
    const std::string cmd = req["cmd"].get<std::string>();
    if (cmd == "status") return {{"ok", true}, {"status", toJson(status())}};
    if (cmd == "estop") {
      if (pipeline_) pipeline_->requestEstop();
      robot_->emergencyStop();
      estop_idle_ = true;
      spdlog::warn("emergency stop requested over the control socket");
      return {{"ok", true}, {"message", "emergency stop latched"}};
    }
    if (cmd == "release") {
      estop_idle_ = false;
      if (pipeline_) pipeline_->release();
      robot_->enableMotors(true);
      spdlog::info("emergency stop released");
      return {{"ok", true}, {"message", "emergency stop released"}};
    }
    if (cmd == "idle") {
      pipeline_.reset();
      navigator_.reset();
      robot_->stop();
      map_.clear();
      return {{"ok", true}, {"message", "idle"}};
    }
    if (cmd == "repeat") {
      if (!req.contains("map") || !req["map"].is_string()) return {{"ok", false}, {"error", "repeat needs \"map\""}};
      startRepeat(req["map"].get<std::string>());
      return {{"ok", true}, {"message", "repeating " + map_}};
    }
    return {{"ok", false}, {"error", "unknown command '" + cmd + "' (status, estop, release, idle, repeat)"}};
  }

  void startRepeat(const std::string& map_dir) {
    pipeline_.reset();
    navigator_ = linenav::Navigator::load(map_dir, camera_->intrinsics(),
                                          linenav::NavigatorOptions::fromConfig(config_));
    map_ = map_dir;
    pipeline_ = std::make_unique<linenav::pipeline::RepeatPipeline>(
        config_, *camera_, *robot_, *navigator_, [](linenav::pipeline::FaultReason r, const std::string& detail) {
          spdlog::error("emergency stop latched: {} ({})", linenav::pipeline::toString(r), detail);
        });
    pipeline_->start();
    spdlog::info("repeat mode: map {} with {} key images", map_dir, navigator_->map().size());
  }

  StatusSnapshot status() const {
    StatusSnapshot s;
    if (pipeline_) {
      s = pipeline_->status();
      s.map = map_;
    } else {
      const auto r = robot_->state();
      s.robot.connected = r.link != linenav::pioneer::LinkState::kDisconnected;
      s.robot.link_ok = r.link == linenav::pioneer::LinkState::kConnected;
      s.robot.motors_enabled = r.motors_enabled;
      s.robot.battery_v = r.battery_v;
      s.estop = estop_idle_;
      s.estop_reason = estop_idle_ ? "operator_request" : "none";
    }
    s.robot.port = config_.robot.port;
    return s;
  }

  [[nodiscard]] bool healthy() const { return !pipeline_ || pipeline_->healthy(); }

 private:
  std::unique_ptr<linenav::camera::Camera> openCamera() {
    linenav::camera::OpenOptions o;
    o.width = config_.camera.width;
    o.height = config_.camera.height;
    o.fps = config_.camera.fps;
    o.calibration = config_.camera.calibration;
    // The simulated world follows the simulated robot: render from its ground truth.
    auto* simulated = dynamic_cast<linenav::sim::SimulatedRobot*>(robot_.get());
    const auto uri = linenav::camera::parseCameraUri(config_.camera.uri);
    if (simulated != nullptr && uri.scheme == "sim") {
      const auto world = linenav::sim::loadWorld(linenav::sim::findWorld(uri.target.empty() ? "corridor" : uri.target));
      linenav::sim::SimCameraOptions co;
      co.fps = config_.camera.fps;
      auto* sim = &simulated->simulator();
      return std::make_unique<linenav::sim::SimCamera>(
          world,
          [sim] {
            const auto t = sim->truth();
            return linenav::sim::PoseSample{t.pose, t.velocity, t.pose, 0.0};
          },
          co);
    }
    return linenav::camera::openCamera(config_.camera.uri, o);
  }

  linenav::core::DaemonConfig config_;
  std::unique_ptr<linenav::pioneer::Robot> robot_;
  std::unique_ptr<linenav::camera::Camera> camera_;
  std::unique_ptr<linenav::Navigator> navigator_;
  std::unique_ptr<linenav::pipeline::RepeatPipeline> pipeline_;
  std::string map_;
  bool estop_idle_ = false;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"linenavd: line-segment visual navigation daemon"};
  std::string config_path = "/etc/linenav/linenavd.yaml";
  bool check_only = false;
  app.add_option("-c,--config", config_path, "configuration file")->capture_default_str();
  app.add_flag("--check", check_only, "validate the configuration and exit");
  CLI11_PARSE(app, argc, argv);

  linenav::core::DaemonConfig config;
  try {
    config = linenav::core::loadConfig(config_path);
  } catch (const linenav::core::ConfigError& e) {
    std::cerr << "linenavd: " << e.what() << "\n";
    return 2;
  }
  if (check_only) {
    std::cout << "linenavd: " << config_path << " is valid\n";
    return 0;
  }
  linenav::core::LogOptions log;
  log.level = config.log.level;
  log.sink = config.log.sink;
  log.file = config.log.file;
  log.file_max_mb = config.log.file_max_mb;
  log.file_count = config.log.file_count;
  log.async = config.log.async;
  log.name = "linenavd";
  linenav::core::setupLogging(log);
  if (config.pipeline.lock_memory) {
    const auto mem = linenav::core::lockMemory();
    if (!mem.locked) spdlog::warn("{}", mem.warning);
  }
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);

  try {
    Daemon daemon(config);
    linenav::pipeline::ControlServer server(config.status.socket,
                                            [&daemon](const json& req) { return daemon.handle(req); });
    if (!config.navigation.map.empty()) daemon.startRepeat(config.navigation.map);
    sd_notify(0, "READY=1");
    spdlog::info("linenavd ready; status on {}", config.status.socket);
    while (!g_stop.load()) {
      linenav::core::sleepUntil(linenav::core::now() + std::chrono::milliseconds(500));
      const StatusSnapshot s = daemon.status();
      sd_notifyf(0, "STATUS=%s", linenav::pipeline::oneLine(s).c_str());
      // Idle: the daemon itself is the only thing to keep alive.
      if (daemon.healthy() && s.mode == "idle") sd_notify(0, "WATCHDOG=1");
    }
    sd_notify(0, "STOPPING=1");
    spdlog::info("linenavd stopping");
  } catch (const std::exception& e) {
    spdlog::critical("{}", e.what());
    std::cerr << "linenavd: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
