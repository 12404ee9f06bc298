// linenavd's wiring; see daemon.hpp.
#include "linenav/pipeline/runtime/daemon.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <ctime>

#include "linenav/core/clock.hpp"
#include "linenav/drivers/camera/sim_camera.hpp"
#include "linenav/drivers/sim/pioneer/sim_bench.hpp"
#include "linenav/drivers/usb/gamepad_supervisor.hpp"
#include "linenav/drivers/usb/libusb_gamepad.hpp"

namespace linenav::pipeline {

namespace {

using nlohmann::json;
using namespace std::chrono_literals;

// The scripted teach driver of the simulated world: pure pursuit along the world's path
// at its speeds (as `linenav sim record` drives it), from the simulated robot's true pose.
TeachDriver pathDriver(const sim::WorldDesc& world, const sim::SimulatedPioneer& simulator) {
  auto path = std::make_shared<sim::Path>(world.path.waypoints);
  const sim::PathDesc speeds = world.path;
  constexpr double kLookahead = 1.0;  // m, a smooth operator (sim_loop::TeachOptions)
  return [path, speeds, &simulator](core::Timestamp) -> std::optional<core::VelocityCommand> {
    const core::Pose2 pose = simulator.truth().pose;
    const sim::Path::Projection pr = path->project({pose.x, pose.y});
    if (path->length() - pr.along < 0.03) return std::nullopt;
    const double v = path->distanceToCorner(pr.along) < speeds.turn_zone ? speeds.turn_speed : speeds.speed;
    const double target = pr.along + kLookahead;
    Eigen::Vector2d goal = path->pointAt(target);
    if (target > path->length()) {
      const auto& w = path->waypoints();
      goal = w.back() + (target - path->length()) * (w.back() - w[w.size() - 2]).normalized();
    }
    const double alpha = core::wrapAngle(std::atan2(goal.y() - pose.y, goal.x() - pose.x) - pose.theta);
    if (std::abs(alpha) > 1.2) return core::VelocityCommand{0.0, std::copysign(0.5, alpha)};
    return core::VelocityCommand{v, 2.0 * v * std::sin(alpha) / kLookahead};
  };
}

}  // namespace

pioneer::ArcosOptions arcosOptions(const core::DaemonConfig& config) {
  pioneer::ArcosOptions o;
  o.baud = config.robot.baud;
  o.command_period = core::fromSeconds(config.robot.command_period_s);
  o.link_timeout = core::fromSeconds(config.robot.link_timeout_s);
  o.reconnect = config.robot.reconnect == "always" ? pioneer::ReconnectPolicy::kAlways : pioneer::ReconnectPolicy::kNever;
  return o;
}

std::optional<sim::WorldDesc> simulatedWorld(const core::DaemonConfig& config) {
  const camera::CameraUri uri = camera::parseCameraUri(config.camera.uri);
  if (uri.scheme != "sim") return std::nullopt;
  return sim::loadWorld(sim::findWorld(uri.target.empty() ? "corridor" : uri.target));
}

DaemonDevices openDevices(const core::DaemonConfig& config, sim::SimPioneerOptions sim_options,
                          std::optional<core::Pose2> start) {
  DaemonDevices d;
  d.world = simulatedWorld(config);
  if (start) {
    sim_options.start = *start;
  } else if (d.world) {
    sim_options = sim::pioneerAtPathStart(*d.world, sim_options);
  }
  d.robot = sim::openRobot(config.robot.port, arcosOptions(config), sim_options);
  d.robot->connect();
  d.simulated = dynamic_cast<sim::SimulatedRobot*>(d.robot.get());
  if (d.simulated != nullptr && d.world) {
    // The simulated world follows the simulated robot: render from its ground truth.
    sim::SimCameraOptions o;
    o.fps = config.camera.fps;
    d.camera = sim::cameraFollowing(*d.world, *d.simulated, o);
  } else {
    camera::OpenOptions o;
    o.width = config.camera.width;
    o.height = config.camera.height;
    o.fps = config.camera.fps;
    o.calibration = config.camera.calibration;
    d.camera = camera::openCamera(config.camera.uri, o);
  }
  if (!config.gamepad.device.empty()) {
    d.usb = std::make_shared<usb::UsbContext>();
    usb::TeleopConfig t;
    t.max_v = config.gamepad.max_v;
    t.max_omega = config.gamepad.max_omega;
    d.gamepad = usb::superviseGamepad(*d.usb, config.gamepad.device, t);
  }
  return d;
}

Daemon::Daemon(core::DaemonConfig config, DaemonDevices devices)
    : config_(std::move(config)), devices_(std::move(devices)), latch_store_(config_.state.dir) {
  if (!devices_.robot || !devices_.camera) throw std::invalid_argument("Daemon: a robot and a camera are needed");
  started_ = core::now();
  if (std::optional<LatchRecord> kept = latch_store_.load()) {
    devices_.robot->emergencyStop();
    kept->detail = "latched before the daemon started: " + kept->detail;
    latch_ = kept;
    last_event_ = "started latched (" + latch_store_.path() + ")";
    spdlog::warn("emergency stop still latched from before: {} ({}); linenavctl release clears it", kept->reason,
                 kept->detail);
  }
  if (devices_.gamepad) {
    const usb::TeleopOutput g = devices_.gamepad->output();
    gamepad_estops_ = g.estop_requests;
    gamepad_releases_ = g.release_requests;
  }
  supervisor_ = std::jthread([this](std::stop_token s) { supervise(s); });
}

Daemon::~Daemon() {
  supervisor_.request_stop();
  if (supervisor_.joinable()) supervisor_.join();
  const std::lock_guard<std::mutex> lock(mutex_);
  try {
    idleLocked("");
  } catch (const std::exception& e) {
    spdlog::error("stopping: {}", e.what());
  }
}

std::string Daemon::mode() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  switch (mode_) {
    case Mode::teach: return "teach";
    case Mode::repeat: return "repeat";
    case Mode::idle: break;
  }
  return "idle";
}

json Daemon::handle(const json& req) {
  const std::string cmd = req.value("cmd", std::string());
  try {
    if (cmd == "status") return {{"ok", true}, {"status", toJson(status())}};
    if (cmd == "estop") {
      estop("emergency stop requested over the control socket");
      return {{"ok", true}, {"message", "emergency stop latched"}};
    }
    if (cmd == "release") {
      release();
      return {{"ok", true}, {"message", "emergency stop released"}};
    }
    if (cmd == "idle") {
      idle();
      return {{"ok", true}, {"message", "idle"}};
    }
    if (cmd == "repeat") {
      if (!req.contains("map") || !req["map"].is_string()) return {{"ok", false}, {"error", "repeat needs \"map\""}};
      startRepeat(req["map"].get<std::string>());
      return {{"ok", true}, {"message", "repeating " + req["map"].get<std::string>()}};
    }
    if (cmd == "teach") {
      if (!req.contains("dir") || !req["dir"].is_string()) return {{"ok", false}, {"error", "teach needs \"dir\""}};
      startTeach(req["dir"].get<std::string>());
      return {{"ok", true}, {"message", "teaching into " + req["dir"].get<std::string>()}};
    }
  } catch (const std::exception& e) {
    return {{"ok", false}, {"error", e.what()}};
  }
  return {{"ok", false}, {"error", "unknown command '" + cmd + "' (status, estop, release, idle, teach, repeat)"}};
}

void Daemon::refuseWhenLatchedLocked(const char* what) const {
  if (latch_) {
    throw std::runtime_error(std::string("cannot start ") + what + ": emergency stop latched (" + latch_->reason +
                             "); `linenavctl release` clears it");
  }
}

void Daemon::startRepeat(const std::string& map_dir, std::shared_ptr<FrameTrace> trace) {
  const std::lock_guard<std::mutex> lock(mutex_);
  refuseWhenLatchedLocked("repeat");
  auto navigator = Navigator::load(map_dir, devices_.camera->intrinsics(), NavigatorOptions::fromConfig(config_));
  idleLocked("");
  navigator_ = std::move(navigator);
  map_ = map_dir;
  pipeline_ = std::make_unique<RepeatPipeline>(config_, *devices_.camera, *devices_.robot, *navigator_,
                                               [](FaultReason r, const std::string& detail) {
                                                 spdlog::error("emergency stop latched: {} ({})", toString(r), detail);
                                               });
  // Run log (run_log.hpp): the pipeline fills its trace, its own thread writes the files.
  run_log_ = startRunLog(config_, map_dir, navigator_->map(), *devices_.robot, trace);
  pipeline_->setTrace(run_log_ ? run_log_->trace() : std::move(trace));
  devices_.robot->enableMotors(true);
  pipeline_->start();
  mode_ = Mode::repeat;
  end_seen_ = {};
  last_event_.clear();
  spdlog::info("repeat mode: map {} with {} key images", map_dir, navigator_->map().size());
}

TeachDriver Daemon::teachDriverLocked() {
  if (config_.teach.driver == "path") {
    if (devices_.simulated == nullptr || !devices_.world) {
      throw std::runtime_error("teach.driver = path drives the simulated world's path: needs robot.port = sim: and "
                               "camera.uri = sim:WORLD");
    }
    return pathDriver(*devices_.world, devices_.simulated->simulator());
  }
  if (!devices_.gamepad) {
    throw std::runtime_error("teach.driver = gamepad but gamepad.device is empty: no one could drive the robot");
  }
  std::shared_ptr<usb::GamepadSupervisor> pad = devices_.gamepad;
  return [pad](core::Timestamp now) -> std::optional<core::VelocityCommand> { return pad->output(now).command; };
}

void Daemon::startTeach(const std::string& dir) {
  const std::lock_guard<std::mutex> lock(mutex_);
  refuseWhenLatchedLocked("teach");
  TeachDriver driver = teachDriverLocked();
  idleLocked("");
  TeachSessionOptions o;
  o.dir = dir;
  o.record_hz = config_.teach.record_hz;
  o.meta.source = config_.camera.uri;
  o.meta.world = devices_.world ? devices_.world->name : std::string();
  if (devices_.world) {
    const sim::CameraMount mount;
    o.meta.camera_height = mount.height;
    o.meta.camera_delta = mount.delta;
    o.meta.camera_tilt = mount.tilt;
  }
  o.pool_slots = config_.pipeline.frame_pool_slots;
  o.acquire = config_.pipeline.acquire;
  o.recorder = config_.pipeline.extract;  // the recorder takes the extract stage's CPU
  o.drive = config_.pipeline.control;
  teach_ = std::make_unique<TeachSession>(o, *devices_.camera, *devices_.robot, std::move(driver));
  devices_.robot->enableMotors(true);
  teach_->start();
  mode_ = Mode::teach;
  recording_ = dir;
  last_event_.clear();
  spdlog::info("teach mode: recording into {} at {} Hz, driver {}", dir, o.record_hz, config_.teach.driver);
}

void Daemon::idleLocked(const std::string& event) {
  if (pipeline_) {
    pipeline_->stop();
    pipeline_.reset();
  }
  navigator_.reset();
  if (teach_) {
    try {
      const std::int64_t frames = teach_->finish();
      spdlog::info("teach recording {} finished: {} frames", recording_, frames);
    } catch (const std::exception& e) {
      teach_.reset();
      devices_.robot->stop();
      mode_ = Mode::idle;
      last_event_ = "teach recording failed: " + std::string(e.what());
      throw std::runtime_error(last_event_);
    }
    teach_.reset();
  }
  devices_.robot->stop();
  mode_ = Mode::idle;
  if (run_log_) {  // run log, after the stop: the pipeline has stopped, the trace is complete
    run_log_->finish(event.empty() ? "stopped (idle, another mode or the daemon's exit)" : event);
    run_log_.reset();
  }
  if (!event.empty()) {
    last_event_ = event;
    spdlog::info("{}", event);
  }
}

void Daemon::idle() {
  const std::lock_guard<std::mutex> lock(mutex_);
  idleLocked("");
}

void Daemon::latchLocked(FaultReason reason, const std::string& detail) {
  if (latch_) return;
  // The robot first, the record second: the file write must never delay the stop.
  devices_.robot->emergencyStop();
  if (pipeline_) pipeline_->requestEstop();
  LatchRecord r{toString(reason), detail, core::utcIsoNow()};
  latch_ = r;
  if (run_log_) run_log_->recordLatch(r.reason, r.detail);  // run log
  try {
    latch_store_.latch(r);
  } catch (const std::exception& e) {
    spdlog::error("emergency stop latched but not persisted: {}", e.what());
  }
  spdlog::error("emergency stop latched: {} ({})", r.reason, r.detail);
  if (teach_) idleLocked("teach ended by the emergency stop");
}

void Daemon::estop(const std::string& detail) {
  const std::lock_guard<std::mutex> lock(mutex_);
  latchLocked(FaultReason::operator_request, detail);
}

void Daemon::release() {
  const std::lock_guard<std::mutex> lock(mutex_);
  latch_store_.clear();
  latch_.reset();
  if (pipeline_) {
    pipeline_->release();
  } else {
    devices_.robot->enableMotors(true);
  }
  spdlog::info("emergency stop released");
}

void Daemon::supervise(std::stop_token stop) {
  core::PeriodicTimer timer(20ms);
  while (!stop.stop_requested()) {
    const core::Timestamp now = timer.wait();
    const std::lock_guard<std::mutex> lock(mutex_);
    try {
      if (devices_.gamepad) {
        const usb::TeleopOutput g = devices_.gamepad->output(now);
        if (g.estop_requests > gamepad_estops_) latchLocked(FaultReason::operator_request, "gamepad e-stop button");
        gamepad_estops_ = g.estop_requests;
        if (g.release_requests > gamepad_releases_ && latch_) {
          latch_store_.clear();
          latch_.reset();
          if (pipeline_) {
            pipeline_->release();
          } else {
            devices_.robot->enableMotors(true);
          }
          spdlog::info("emergency stop released from the gamepad");
        }
        gamepad_releases_ = g.release_requests;
      }
      const pioneer::RobotState robot = devices_.robot->state();
      if (mode_ == Mode::repeat && pipeline_) {
        // The watchdog thread latched: keep its verdict across restarts.
        if (pipeline_->latched() && !latch_) {
          const StatusSnapshot s = pipeline_->status();
          latchLocked(pipeline_->faultReason(), s.estop_detail);
        }
        const StatusSnapshot s = pipeline_->status();
        const bool still = std::abs(robot.v) < 1e-3 && std::abs(robot.omega) < 1e-3 && s.v == 0.0;
        if (s.nav_state == toString(NavState::end_of_map) && still && !pipeline_->latched()) {
          if (end_seen_ == core::Timestamp{}) end_seen_ = now;
          if (now - end_seen_ > 300ms) idleLocked("repeat ended: end of map");
        } else {
          end_seen_ = {};
        }
      } else if (mode_ == Mode::teach && teach_) {
        if (robot.link != pioneer::LinkState::kConnected) {
          latchLocked(FaultReason::robot_link_lost, "robot link lost while teaching");
        } else if (now - teach_->lastFrame() > core::fromSeconds(config_.camera.lost_after_s)) {
          latchLocked(FaultReason::camera_lost, "no camera frame while teaching");
        } else if (teach_->failed()) {
          devices_.robot->stop();
          idleLocked("teach stopped: " + teach_->error());
        } else if (teach_->driverDone()) {
          idleLocked("teach ended: the scripted driver reached the path's end");
        }
      }
    } catch (const std::exception& e) {
      spdlog::error("supervisor: {}", e.what());
    }
  }
}

StatusSnapshot Daemon::status() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  StatusSnapshot s;
  if (mode_ == Mode::repeat && pipeline_) {
    s = pipeline_->status();
    s.map = map_;
  } else {
    s.robot = robotStatus(devices_.robot->state());
    s.mode = "idle";
    if (mode_ == Mode::teach && teach_) {
      s.mode = "teach";
      s.recording = recording_;
      s.frames = teach_->framesWritten();
      s.drops = teach_->drops();
      const core::VelocityCommand c = teach_->lastCommand();
      s.v = c.v;
      s.omega = c.omega;
      s.healthy = !teach_->failed();
    }
  }
  s.uptime_s = core::toSeconds(core::now() - started_);
  s.last_event = last_event_;
  if (latch_) {
    s.estop = true;
    s.estop_reason = latch_->reason;
    s.estop_detail = latch_->detail;
  }
  s.robot.port = config_.robot.port;
  return s;
}

void Daemon::injectStall(core::Duration d) {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (!pipeline_) throw std::logic_error("injectStall: no repeat pipeline runs");
  pipeline_->injectStall(d);
}

bool Daemon::healthy() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (pipeline_) return pipeline_->healthy();
  if (teach_) return !teach_->failed();
  return true;
}

}  // namespace linenav::pipeline
