// SPDX-License-Identifier: MIT
// linenavd's wiring as a class, so tests run the whole daemon in-process: the devices, at
// most one running mode, the emergency-stop latch and the armed marker (estop_latch.hpp),
// and the requests of the control socket. linenavd's main only loads the config, opens the
// devices (devices::openDevices), serves the socket and talks to systemd.
//
// Modes:
//   idle    nothing runs; the robot is stopped.
//   paused  a map is loaded, nothing runs, the robot is stopped: after a release in repeat,
//           or at start with navigation.map set. `resume` repeats it from here.
//   teach   TeachSession: acquisition + recorder + a driver (the gamepad, whose dead-man
//           button must be held for any motion, or with teach.driver = path the simulated
//           world's path). Ends when told (idle, repeat), when the scripted driver reaches
//           the path's end, or on an emergency stop; the recording is finished.
//   repeat  RepeatPipeline on a loaded map. At the end of the map, once the robot stands
//           still, the daemon stops the pipeline and goes idle ("repeat ended: end of map").
//
// Nothing moves the robot without an operator's command. The robot is only commanded from
// inside a TeachSession or a RepeatPipeline, and only startTeach(), startRepeat() and
// resume() start one (the control socket's operator commands teach, repeat, resume; tests
// call them directly). Each refuses while the latch is tripped, enables the motors only
// after writing the armed marker, and checks the latch again after starting. Nothing else
// starts motion: release() clears the latch and leaves the robot stopped (paused or idle,
// motors off until a motion command), a map in the config is only loaded (paused), and a
// daemon that finds the armed marker of an earlier process starts latched with reason
// unclean_restart.
//
// Emergency stop: whoever stops (the control socket's estop, the gamepad's e-stop button,
// the repeat watchdog, robot link or camera loss in teach mode) calls
// Robot::emergencyStop() and trips the latch, lock-free. The supervisor thread is the
// latch's one writer: it records each trip in state.dir, logs it, and performs release()
// for whoever asks. Teach, repeat and resume are refused while tripped.
//
// Threads: status() and estop() run on the control socket's I/O thread and never wait for
// anything slow (the state mutex is held only to read or swap pointers). Operator commands
// run on the socket's worker thread and take the transition mutex, which serializes mode
// changes (loading a map can take seconds). The supervisor (100 Hz, and woken by every
// trip) only try-locks the transition mutex for the changes it makes on its own (end of
// map, end of teach), so it never waits behind an operator command. No pipeline thread
// takes either mutex.
#pragma once

#include <nlohmann/json.hpp>

#include <atomic>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "linenav/core/config.hpp"
#include "linenav/drivers/camera/camera.hpp"
#include "linenav/drivers/devices/devices.hpp"
#include "linenav/drivers/pioneer/robot.hpp"
#include "linenav/pipeline/map/navigator.hpp"
#include "linenav/pipeline/runtime/access_policy.hpp"
#include "linenav/pipeline/runtime/control_socket.hpp"
#include "linenav/pipeline/runtime/estop_latch.hpp"
#include "linenav/pipeline/runtime/live_view.hpp"
#include "linenav/pipeline/runtime/repeat_pipeline.hpp"
#include "linenav/pipeline/runtime/run_log.hpp"
#include "linenav/pipeline/runtime/status.hpp"
#include "linenav/pipeline/runtime/teach_session.hpp"

namespace linenav::pipeline {

// What the daemon drives, opened by devices::openDevices (drivers/devices): the robot
// (connected), the camera (started), the gamepad and the teach driver, as interfaces; a
// simulated set's ground truth and recording description through its SimulationControl.
using DaemonDevices = devices::Devices;

class Daemon {
 public:
  Daemon(core::DaemonConfig config, DaemonDevices devices);
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  // One control-socket request from `peer` (roles are enforced by the ControlServer; the
  // teach and repeat paths are confined here): {"cmd": status|watch|estop|release|idle|
  // teach|repeat|resume, ...}.
  [[nodiscard]] nlohmann::json handle(const nlohmann::json& request, const Peer& peer);

  // Operator commands. Each throws std::runtime_error saying why when it cannot be done.
  // A repeat with a trace records every frame's way through the stages (diagnostics).
  void startRepeat(const std::string& map_dir, std::shared_ptr<FrameTrace> trace = {});
  // The same along a planned route of a map of several routes (map/route_planner.hpp): the
  // plan is made, and refused with the unknown route or key image named, before anything
  // stops or starts. Returns the plan's description.
  std::string startRepeat(const std::string& map_dir, const map::RouteRequest& route,
                          std::shared_ptr<FrameTrace> trace = {});
  // Repeats the paused map again (from initial localization); returns it.
  std::string resume();
  void startTeach(const std::string& dir);
  void idle();
  // Returns false when nothing was latched.
  bool release();
  // Any thread, never blocks: stops the robot and trips the latch. Returns whether this
  // call tripped it (false: it was tripped already).
  bool estop(const std::string& detail) noexcept;

  [[nodiscard]] StatusSnapshot status() const;
  // What systemd's WATCHDOG=1 reports outside repeat (in repeat: its watchdog thread).
  [[nodiscard]] bool healthy() const;
  [[nodiscard]] RunMode mode() const;
  [[nodiscard]] const AccessPolicy& access() const noexcept { return access_; }
  // The control socket's counters, for status (set once the server runs; empty: none).
  void setServerStats(std::function<ServerStatus()> stats);

  // Fault injection for bench tests: the repeat pipeline's match stage sleeps d once.
  void injectStall(core::Duration d);

  [[nodiscard]] pioneer::Robot& robot() noexcept { return *devices_.robot; }
  // The live view (view.enabled), or nullptr.
  [[nodiscard]] const LiveView* liveView() const noexcept { return view_.get(); }

 private:
  void supervise(std::stop_token stop);
  void superviseModes(core::Timestamp now);
  // With transition_ held:
  void refuseWhenLatched(const char* what) const;
  void startPipelineLocked(std::unique_ptr<Navigator> fresh, const std::string& map_dir,
                           std::shared_ptr<FrameTrace> trace);
  void stopModeLocked(const std::string& event, bool keep_map);
  bool releaseLocked(const std::string& who);
  void releaseLatch();           // on the supervisor itself, or by asking it
  std::string releaseOnOwner();  // the supervisor: empty on success, else why not
  void recordLatch();            // the supervisor: records and logs a new trip
  void setEvent(const std::string& event);

  core::DaemonConfig config_;
  DaemonDevices devices_;
  AccessPolicy access_;
  EstopLatch latch_;
  ArmedMarker armed_;
  std::atomic<bool> armed_now_{false};

  std::mutex transition_;     // mode changes (operator commands, the supervisor's try_lock)
  mutable std::mutex state_;  // the fields below; held briefly, never across I/O or joins
  RunMode mode_ = RunMode::idle;
  std::unique_ptr<Navigator> navigator_;
  std::unique_ptr<RepeatPipeline> pipeline_;
  std::unique_ptr<TeachSession> teach_;
  std::shared_ptr<RunLog> run_log_;  // the repeat's run directory (run_log.hpp); shared with recordLatch
  std::string map_;
  std::string recording_;
  std::string last_event_;
  std::function<ServerStatus()> server_stats_;
  std::unique_ptr<LiveView> view_;  // view.enabled; outlives every pipeline (stopped in ~Daemon)

  // release() asks the supervisor (the latch's writer) and waits for its answer.
  std::mutex release_mutex_;
  std::condition_variable release_cv_;
  std::uint64_t release_requested_ = 0;
  std::uint64_t release_done_ = 0;
  std::string release_error_;
  int supervisor_wake_fd_ = -1;
  std::atomic<std::thread::id> supervisor_id_{};

  // The supervisor's own.
  core::Timestamp end_seen_{};  // when the repeat was first seen stopped at the end of the map
  std::uint64_t gamepad_estops_ = 0;
  std::uint64_t gamepad_releases_ = 0;
  bool gamepad_release_pending_ = false;
  core::Timestamp started_{};
  std::jthread supervisor_;
};

}  // namespace linenav::pipeline
