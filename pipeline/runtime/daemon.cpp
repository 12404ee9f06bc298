// SPDX-License-Identifier: MIT
// linenavd's wiring; see daemon.hpp.
#include "linenav/pipeline/runtime/daemon.hpp"

#include <poll.h>
#include <spdlog/spdlog.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <ctime>

#include "linenav/core/clock.hpp"
#include "linenav/drivers/usb/gamepad_supervisor.hpp"
#include "linenav/pipeline/runtime/obstacle_stage.hpp"

namespace linenav::pipeline {

namespace {

using nlohmann::json;
using namespace std::chrono_literals;

constexpr auto kSupervisorPeriod = 10ms;

}  // namespace

Daemon::Daemon(core::DaemonConfig config, DaemonDevices devices)
    : config_(std::move(config)),
      devices_(std::move(devices)),
      access_(AccessPolicy::fromConfig(config_)),
      latch_(config_.state.dir),
      armed_(config_.state.dir) {
  if (!devices_.robot || !devices_.camera) throw std::invalid_argument("Daemon: a robot and a camera are needed");
  // A governor that would have no sonar to hear with refuses here, not at the first repeat.
  if (const std::optional<std::string> why =
          obstacleRefusal(config_.obstacle, robotModel(devices_.robot->identity()))) {
    throw std::runtime_error(*why);
  }
  if (config_.view.enabled) {
    const core::Intrinsics& k = devices_.camera->intrinsics();
    view_ = std::make_unique<LiveView>(config_.view, k.width, k.height);
  }
  started_ = core::now();
  supervisor_wake_fd_ = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
  // Until the supervisor runs, this thread is the latch's only writer.
  if (latch_.tripped()) {
    devices_.robot->emergencyStop();
    const LatchRecord r = latch_.current();
    last_event_ = "started latched (" + latch_.path() + ")";
    spdlog::warn("emergency stop still latched from before: {} ({}); linenavctl release clears it", toString(r.reason),
                 r.detailText());
  }
  if (const std::optional<std::string> was = armed_.load()) {
    // The last process ended while the robot was commanded to move, without a clean stop.
    devices_.robot->emergencyStop();
    if (latch_.trip(FaultReason::unclean_restart, "linenavd ended while the robot was commanded to move (" + *was +
                                                      "); check the robot, then linenavctl release")) {
      std::string error;
      if (const std::optional<LatchRecord> r = latch_.record(&error)) {
        spdlog::error("emergency stop latched: {} ({})", toString(r->reason), r->detailText());
      }
      if (!error.empty()) spdlog::error("emergency stop latched but not persisted: {}", error);
      last_event_ = "started latched: unclean restart";
    }
    try {
      armed_.disarm();  // the latch file holds the state now
    } catch (const std::exception& e) {
      spdlog::error("{}", e.what());
    }
  }
  if (devices_.gamepad) {
    const usb::TeleopOutput g = devices_.gamepad->output();
    gamepad_estops_ = g.estop_requests;
    gamepad_releases_ = g.release_requests;
  }
  if (!config_.navigation.map.empty()) {
    // Preloaded, never started: `linenavctl resume` (an operator) starts the repeat.
    try {
      navigator_ =
          Navigator::load(config_.navigation.map, devices_.camera->intrinsics(), NavigatorOptions::fromConfig(config_));
      map_ = config_.navigation.map;
      mode_ = RunMode::paused;
      spdlog::info("navigation.map = {}: {} key images loaded; paused until `linenavctl resume`", map_,
                   navigator_->map().size());
      if (last_event_.empty()) last_event_ = "map preloaded; `linenavctl resume` starts the repeat";
    } catch (const std::exception& e) {
      spdlog::error("navigation.map = {}: {}; staying idle", config_.navigation.map, e.what());
      last_event_ = "navigation.map not loaded: " + std::string(e.what());
    }
  }
  supervisor_ = std::jthread([this](std::stop_token s) { supervise(s); });
}

Daemon::~Daemon() {
  supervisor_.request_stop();
  const std::uint64_t one = 1;
  if (::write(supervisor_wake_fd_, &one, sizeof one) < 0) {
    // It also wakes on its period.
  }
  if (supervisor_.joinable()) supervisor_.join();
  const std::lock_guard<std::mutex> lock(transition_);
  try {
    stopModeLocked("", false);
  } catch (const std::exception& e) {
    spdlog::error("stopping: {}", e.what());
  }
  ::close(supervisor_wake_fd_);
}

RunMode Daemon::mode() const {
  const std::lock_guard<std::mutex> lock(state_);
  return mode_;
}

void Daemon::setEvent(const std::string& event) {
  const std::lock_guard<std::mutex> lock(state_);
  last_event_ = event;
}

void Daemon::setServerStats(std::function<ServerStatus()> stats) {
  const std::lock_guard<std::mutex> lock(state_);
  server_stats_ = std::move(stats);
}

json Daemon::handle(const json& req, const Peer& peer) {
  const std::string cmd = req.is_object() ? req.value("cmd", std::string()) : std::string();
  try {
    if (cmd == "status" || cmd == "watch") return {{"ok", true}, {"status", toJson(status())}};
    if (cmd == "estop") {
      const bool tripped = estop("emergency stop requested over the control socket (uid " + std::to_string(peer.uid) +
                                 ", pid " + std::to_string(peer.pid) + ")");
      return okReply(tripped ? "emergency stop latched"
                             : std::string("emergency stop latched already (") + toString(latch_.reason()) + ")");
    }
    if (cmd == "view") {
      if (!view_) return errorReply("the live view is off (view.enabled is false in the daemon's config)");
      return {{"ok", true}, {"view", toJson(view_->stats())}};
    }
    if (cmd == "release") {
      if (!release()) return okReply("no emergency stop is latched");
      return okReply("emergency stop released; the robot stays stopped until `linenavctl resume` or `repeat`");
    }
    if (cmd == "idle") {
      idle();
      return okReply("idle");
    }
    if (cmd == "resume") return okReply("repeating " + resume() + " from initial localization");
    if (cmd == "repeat") {
      if (!req.contains("map") || !req["map"].is_string()) return errorReply("repeat needs \"map\"");
      const std::string map = access_.confine(req["map"].get<std::string>(), true);
      // Optional: a route of a map of several routes, or a key image to go to (route_planner.hpp).
      map::RouteRequest route;
      if (req.contains("route")) {
        if (!req["route"].is_string() || req["route"].get<std::string>().empty()) {
          return errorReply("repeat: \"route\" must be a route name");
        }
        route.route = req["route"].get<std::string>();
      }
      for (const char* key : {"to", "from"}) {
        if (!req.contains(key)) continue;
        if (!req[key].is_number_integer())
          return errorReply(std::string("repeat: \"") + key + "\" must be a key image id");
        (std::string(key) == "to" ? route.to : route.from) = req[key].get<int>();
      }
      if (route.empty()) {
        startRepeat(map);
        return okReply("repeating " + map);
      }
      return okReply("repeating " + map + ", " + startRepeat(map, route));
    }
    if (cmd == "teach") {
      if (!req.contains("dir") || !req["dir"].is_string()) return errorReply("teach needs \"dir\"");
      const std::string dir = access_.confine(req["dir"].get<std::string>(), false);
      startTeach(dir);
      return okReply("teaching into " + dir);
    }
  } catch (const std::exception& e) {
    return errorReply(e.what());
  }
  return errorReply("unknown command '" + cmd + "' (status, watch, view, estop, release, idle, teach, repeat, resume)");
}

bool Daemon::estop(const std::string& detail) noexcept {
  // The robot first: the latch only records the stop.
  devices_.robot->emergencyStop();
  return latch_.trip(FaultReason::operator_request, detail);
}

void Daemon::refuseWhenLatched(const char* what) const {
  if (latch_.tripped()) {
    throw std::runtime_error(std::string("cannot start ") + what + ": emergency stop latched (" +
                             toString(latch_.reason()) + "); `linenavctl release` clears it");
  }
}

void Daemon::startRepeat(const std::string& map_dir, std::shared_ptr<FrameTrace> trace) {
  (void)startRepeat(map_dir, map::RouteRequest{}, std::move(trace));
}

std::string Daemon::startRepeat(const std::string& map_dir, const map::RouteRequest& route,
                                std::shared_ptr<FrameTrace> trace) {
  const std::lock_guard<std::mutex> lock(transition_);
  refuseWhenLatched("repeat");
  // Loading and planning first: a map or a route that cannot be followed changes nothing.
  auto navigator =
      Navigator::load(map_dir, devices_.camera->intrinsics(), NavigatorOptions::fromConfig(config_), route);
  std::string plan = map::describe(route) + ": " + std::to_string(navigator->map().size()) + " key images";
  if (!route.empty()) spdlog::info("repeat {}: {}", map_dir, plan);
  stopModeLocked("", false);
  startPipelineLocked(std::move(navigator), map_dir, std::move(trace));
  return plan;
}

std::string Daemon::resume() {
  const std::lock_guard<std::mutex> lock(transition_);
  refuseWhenLatched("resume");
  std::string map;
  {
    const std::lock_guard<std::mutex> state(state_);
    if (mode_ == RunMode::repeat) throw std::runtime_error("already repeating " + map_);
    if (mode_ != RunMode::paused || !navigator_) {
      throw std::runtime_error("nothing to resume: no map is loaded (`linenavctl repeat MAP` loads one)");
    }
    map = map_;
  }
  startPipelineLocked(nullptr, map, {});
  return map;
}

// The one place a repeat starts (startRepeat, resume): an operator's command.
void Daemon::startPipelineLocked(std::unique_ptr<Navigator> fresh, const std::string& map_dir,
                                 std::shared_ptr<FrameTrace> trace) {
  Navigator* navigator = fresh ? fresh.get() : nullptr;
  if (navigator == nullptr) {
    const std::lock_guard<std::mutex> state(state_);
    navigator = navigator_.get();
  }
  navigator->restart();  // from initial localization: the robot may have been moved meanwhile
  auto pipeline = std::make_unique<RepeatPipeline>(config_, *devices_.camera, *devices_.robot, *navigator, &latch_);
  // Run log (run_log.hpp): the pipeline fills its trace, the log's own thread writes the files.
  std::shared_ptr<RunLog> run_log = startRunLog(config_, map_dir, navigator->map(), *devices_.robot, trace);
  pipeline->setTrace(run_log ? run_log->trace() : std::move(trace));
  if (view_) view_->setMapDirectory(map_dir);  // the key images' pixels (live_view.hpp)
  if (view_) pipeline->setLiveView(&view_->slot());
  // The marker first: a crash from here on comes back latched.
  armed_.arm("repeat " + map_dir);
  armed_now_.store(true, std::memory_order_release);
  {
    const std::lock_guard<std::mutex> state(state_);
    if (fresh) navigator_ = std::move(fresh);
    map_ = map_dir;
    run_log_ = std::move(run_log);
  }
  if (latch_.tripped()) {  // tripped since refuseWhenLatched: do not enable anything
    stopModeLocked("", true);
    refuseWhenLatched("repeat");
  }
  devices_.robot->enableMotors(true);  // clears the driver's own e-stop with a zero setpoint
  pipeline->start();
  {
    const std::lock_guard<std::mutex> state(state_);
    pipeline_ = std::move(pipeline);
    mode_ = RunMode::repeat;
    last_event_.clear();
  }
  // A trip between the check above and enableMotors() would have been cleared in the driver
  // by it: stop again. The control stage sends nothing while the latch is tripped.
  if (latch_.tripped()) devices_.robot->emergencyStop();
  spdlog::info("repeat mode: map {} with {} key images", map_dir, navigator->map().size());
}

void Daemon::startTeach(const std::string& dir) {
  const std::lock_guard<std::mutex> lock(transition_);
  refuseWhenLatched("teach");
  // teach.driver's, opened with the devices: the gamepad (zero unless its dead-man button is
  // held and its reports are fresh, usb::Teleop) or a registered scripted driver.
  if (!devices_.teach) throw std::runtime_error(devices_.teach_problem);
  TeachDriver driver = devices_.teach;
  stopModeLocked("", false);
  TeachSessionOptions o;
  o.dir = dir;
  o.record_hz = config_.teach.record_hz;
  o.meta = devices_.recording;  // source, and for a simulated set its world and camera mount
  o.pool_slots = config_.pipeline.frame_pool_slots;
  o.acquire = config_.pipeline.acquire;
  o.recorder = config_.pipeline.extract;  // the recorder takes the extract stage's CPU
  o.drive = config_.pipeline.control;
  auto teach = std::make_unique<TeachSession>(o, *devices_.camera, *devices_.robot, std::move(driver));
  armed_.arm("teach " + dir);
  armed_now_.store(true, std::memory_order_release);
  if (latch_.tripped()) {
    (void)teach->finish();
    stopModeLocked("", false);
    refuseWhenLatched("teach");
  }
  devices_.robot->enableMotors(true);
  teach->start();
  {
    const std::lock_guard<std::mutex> state(state_);
    teach_ = std::move(teach);
    mode_ = RunMode::teach;
    recording_ = dir;
    last_event_.clear();
  }
  if (latch_.tripped()) devices_.robot->emergencyStop();
  spdlog::info("teach mode: recording into {} at {} Hz, driver {}", dir, o.record_hz, config_.teach.driver);
}

// Every way out of teach and repeat comes here: the robot ends stopped and the armed marker
// is removed. keep_map: a repeat becomes paused with its map loaded.
void Daemon::stopModeLocked(const std::string& event, bool keep_map) {
  std::unique_ptr<RepeatPipeline> pipeline;
  std::unique_ptr<TeachSession> teach;
  std::unique_ptr<Navigator> navigator;
  std::shared_ptr<RunLog> run_log;
  std::string recording;
  {
    const std::lock_guard<std::mutex> state(state_);
    pipeline = std::move(pipeline_);
    teach = std::move(teach_);
    recording = recording_;
    run_log = std::move(run_log_);
    if (!keep_map) {
      navigator = std::move(navigator_);
      map_.clear();
    }
    mode_ = navigator_ ? RunMode::paused : RunMode::idle;
    if (!event.empty()) last_event_ = event;
  }
  std::string failure;
  if (pipeline) pipeline->stop();  // joins the stages, leaves the robot at zero velocity
  pipeline.reset();                // before the navigator it borrows
  // Run log, after the stop: the pipeline has stopped, its trace is complete.
  if (run_log) run_log->finish(event.empty() ? "stopped (idle, another mode or the daemon's exit)" : event);
  run_log.reset();
  if (teach) {
    try {
      const std::int64_t frames = teach->finish();
      spdlog::info("teach recording {} finished: {} frames", recording, frames);
    } catch (const std::exception& e) {
      failure = "teach recording failed: " + std::string(e.what());
    }
    teach.reset();
  }
  navigator.reset();
  devices_.robot->stop();
  if (armed_now_.exchange(false)) {
    try {
      armed_.disarm();
    } catch (const std::exception& e) {
      // The marker stays: a restart comes back latched, the safe side.
      spdlog::error("{}", e.what());
    }
  }
  if (!event.empty()) spdlog::info("{}", event);
  if (!failure.empty()) {
    setEvent(failure);
    throw std::runtime_error(failure);
  }
}

void Daemon::idle() {
  const std::lock_guard<std::mutex> lock(transition_);
  stopModeLocked("", false);
}

bool Daemon::release() {
  const std::lock_guard<std::mutex> lock(transition_);
  return releaseLocked("an operator");
}

// The one release: the running mode stops first (a repeat becomes paused, a teach idle),
// then the latch is cleared, and the robot stays stopped with its motors off until an
// operator starts motion again.
bool Daemon::releaseLocked(const std::string& who) {
  if (!latch_.tripped()) return false;
  stopModeLocked("", true);
  releaseLatch();
  devices_.robot->stop();
  const RunMode m = mode();
  setEvent("emergency stop released (" + who + "); robot stopped, " +
           (m == RunMode::paused ? std::string("`linenavctl resume` repeats again") : std::string("idle")));
  spdlog::info("emergency stop released by {}; mode {}", who, toString(m));
  return true;
}

void Daemon::releaseLatch() {
  if (std::this_thread::get_id() == supervisor_id_.load() || !supervisor_.joinable()) {
    if (const std::string why = releaseOnOwner(); !why.empty()) throw std::runtime_error(why);
    return;
  }
  std::unique_lock<std::mutex> lock(release_mutex_);
  const std::uint64_t ticket = ++release_requested_;
  const std::uint64_t one = 1;
  if (::write(supervisor_wake_fd_, &one, sizeof one) < 0) {
    // It also looks on its period.
  }
  if (!release_cv_.wait_for(lock, 3s, [&] { return release_done_ >= ticket; })) {
    throw std::runtime_error("release: the supervisor did not answer within 3 s; the stop stays latched");
  }
  if (!release_error_.empty()) throw std::runtime_error(release_error_);
}

void Daemon::recordLatch() {
  std::string error;
  if (const std::optional<LatchRecord> r = latch_.record(&error)) {
    spdlog::error("emergency stop latched: {} ({})", toString(r->reason), r->detailText());
    std::shared_ptr<RunLog> run_log;
    {
      const std::lock_guard<std::mutex> state(state_);
      run_log = run_log_;
    }
    if (run_log) run_log->recordLatch(toString(r->reason), r->detailText());  // run log
  }
  if (!error.empty()) spdlog::error("emergency stop latched but not persisted: {}", error);
}

std::string Daemon::releaseOnOwner() {
  try {
    // The requester of a trip finishes writing its detail within microseconds.
    for (int i = 0; i < 200; ++i) {
      recordLatch();
      if (latch_.release()) return {};
      core::sleepUntil(core::now() + 1ms);
    }
    return "release: a new stop is being recorded; try again";
  } catch (const std::exception& e) {
    return std::string("release: ") + e.what() + "; the stop stays latched";
  }
}

void Daemon::supervise(std::stop_token stop) {
  supervisor_id_.store(std::this_thread::get_id());
  while (!stop.stop_requested()) {
    pollfd fds[2] = {{latch_.wakeFd(), POLLIN, 0}, {supervisor_wake_fd_, POLLIN, 0}};
    (void)::poll(fds, 2,
                 static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(kSupervisorPeriod).count()));
    std::uint64_t drained = 0;
    for (const pollfd& p : fds) {
      if (p.revents & POLLIN) (void)!::read(p.fd, &drained, sizeof drained);
    }
    const core::Timestamp now = core::now();
    try {
      recordLatch();
      {
        std::unique_lock<std::mutex> lock(release_mutex_);
        if (release_requested_ > release_done_) {
          release_error_ = releaseOnOwner();
          release_done_ = release_requested_;
          lock.unlock();
          release_cv_.notify_all();
        }
      }
      if (devices_.gamepad) {
        const usb::TeleopOutput g = devices_.gamepad->output(now);
        if (g.estop_requests > gamepad_estops_) (void)estop("gamepad e-stop button");
        gamepad_estops_ = g.estop_requests;
        if (g.release_requests > gamepad_releases_ && latch_.tripped()) gamepad_release_pending_ = true;
        gamepad_releases_ = g.release_requests;
      }
      if (gamepad_release_pending_) {
        std::unique_lock<std::mutex> lock(transition_, std::try_to_lock);
        if (lock.owns_lock()) {  // else an operator command runs: next pass
          gamepad_release_pending_ = false;
          (void)releaseLocked("the gamepad");
        }
      }
      superviseModes(now);
    } catch (const std::exception& e) {
      spdlog::error("supervisor: {}", e.what());
    }
  }
}

void Daemon::superviseModes(core::Timestamp now) {
  std::string transition;  // the event of a change to make, if any
  bool keep_map = false;
  {
    const std::lock_guard<std::mutex> state(state_);
    const pioneer::RobotState robot = devices_.robot->state();
    if (mode_ == RunMode::repeat && pipeline_) {
      const StatusSnapshot s = pipeline_->status();
      const bool still = std::abs(robot.v) < 1e-3 && std::abs(robot.omega) < 1e-3 && s.v == 0.0;
      if (s.nav_state == NavState::end_of_map && still && !latch_.tripped()) {
        if (end_seen_ == core::Timestamp{}) end_seen_ = now;
        if (now - end_seen_ > 300ms) transition = "repeat ended: end of map";
      } else {
        end_seen_ = {};
      }
    } else if (mode_ == RunMode::teach && teach_) {
      if (latch_.tripped()) {
        transition = "teach ended by the emergency stop";
      } else if (robot.link != pioneer::LinkState::kConnected) {
        devices_.robot->emergencyStop();
        (void)latch_.trip(FaultReason::robot_link_lost, "robot link lost while teaching");
      } else if (now - teach_->lastFrame() > core::fromSeconds(config_.camera.lost_after_s)) {
        devices_.robot->emergencyStop();
        (void)latch_.trip(FaultReason::camera_lost, "no camera frame while teaching");
      } else if (teach_->failed()) {
        devices_.robot->stop();
        transition = "teach stopped: " + teach_->error();
      } else if (teach_->driverDone()) {
        transition = "teach ended: the scripted driver reached the path's end";
      }
    }
  }
  if (transition.empty()) return;
  std::unique_lock<std::mutex> lock(transition_, std::try_to_lock);
  if (!lock.owns_lock()) return;  // an operator command is changing the mode: look again next pass
  try {
    stopModeLocked(transition, keep_map);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
  }
}

StatusSnapshot Daemon::status() const {
  StatusSnapshot s;
  std::function<ServerStatus()> server;
  {
    const std::lock_guard<std::mutex> lock(state_);
    if (mode_ == RunMode::repeat && pipeline_) {
      s = pipeline_->status();
      s.map = map_;
    } else {
      s.robot = robotStatus(devices_.robot->state());
      s.mode = mode_ == RunMode::paused ? RunMode::paused : RunMode::idle;
      if (mode_ == RunMode::paused) {
        s.map = map_;
        if (navigator_) s.key_images = static_cast<int>(navigator_->map().size());
      }
      if (mode_ == RunMode::teach && teach_) {
        s.mode = RunMode::teach;
        s.recording = recording_;
        s.frames = teach_->framesWritten();
        s.drops = teach_->drops();
        const core::VelocityCommand c = teach_->lastCommand();
        s.v = c.v;
        s.omega = c.omega;
        s.healthy = !teach_->failed();
      }
    }
    s.last_event = last_event_;
    server = server_stats_;
  }
  s.uptime_s = core::toSeconds(core::now() - started_);
  const LatchRecord latch = latch_.current();
  s.estop = latch.reason != FaultReason::none;
  s.estop_reason = latch.reason;
  s.estop_detail = latch.detailText();
  s.estop_date = latch.dateText();
  s.armed = armed_now_.load(std::memory_order_acquire);
  s.robot.port = config_.robot.port;
  if (const std::optional<devices::SimulatedRobotTruth> t =
          devices_.simulation ? devices_.simulation->robotTruth() : std::nullopt) {
    s.sim.present = true;
    s.sim.x = t->pose.x;
    s.sim.y = t->pose.y;
    s.sim.theta = t->pose.theta;
    s.sim.v = t->velocity.v;
    s.sim.omega = t->velocity.omega;
    s.sim.commanded_v = t->commanded.v;
    s.sim.commanded_omega = t->commanded.omega;
    s.sim.motors_enabled = t->motors_enabled;
    s.sim.estops = t->estops;
    s.sim.commands = t->commands;
    if (t->estop_received != core::Timestamp{})
      s.sim.last_estop_s = core::toSeconds(t->estop_received.time_since_epoch());
  }
  if (server) s.server = server();
  return s;
}

void Daemon::injectStall(core::Duration d) {
  const std::lock_guard<std::mutex> lock(state_);
  if (!pipeline_) throw std::logic_error("injectStall: no repeat pipeline runs");
  pipeline_->injectStall(d);
}

bool Daemon::healthy() const {
  const std::lock_guard<std::mutex> lock(state_);
  if (pipeline_) return pipeline_->healthy();
  if (teach_) return !teach_->failed();
  return true;
}

}  // namespace linenav::pipeline
