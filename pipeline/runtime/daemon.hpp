// linenavd's wiring as a class, so tests run the whole daemon in-process: the devices, at
// most one running mode (idle, teach, repeat), the persistent emergency-stop latch, and
// the requests of the control socket. linenavd's main only loads the config, opens the
// devices, serves the socket and talks to systemd.
//
// Modes:
//   idle    nothing runs; the robot is stopped.
//   teach   TeachSession: acquisition + recorder + a driver (the gamepad, or with
//           teach.driver = path the simulated world's path). Ends when told (idle, repeat)
//           or when the scripted driver reaches the path's end; the recording is finished.
//   repeat  RepeatPipeline on a loaded map. At the end of the map, once the robot stands
//           still, the daemon stops the pipeline and goes idle ("repeat ended: end of map").
//
// Emergency stop: a latch from any source (linenavctl estop, the gamepad's e-stop button,
// the repeat watchdog, robot link or camera loss in teach mode) stops the robot (E_STOP,
// motors off) and is written to state.dir (EstopLatch) before it is reported; a daemon
// started with a latch on disk starts latched. Teach and repeat are refused while latched;
// only release clears it.
//
// Threads: handle() runs on the control socket's thread, a supervisor thread (50 Hz)
// watches the running mode; both take one mutex, which no pipeline thread ever touches.
#pragma once

#include <nlohmann/json.hpp>

#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "linenav/core/config.hpp"
#include "linenav/drivers/camera/camera.hpp"
#include "linenav/drivers/pioneer/arcos_robot.hpp"
#include "linenav/drivers/pioneer/robot.hpp"
#include "linenav/drivers/sim/pioneer/open_robot.hpp"
#include "linenav/drivers/sim/world.hpp"
#include "linenav/pipeline/map/navigator.hpp"
#include "linenav/pipeline/runtime/estop_latch.hpp"
#include "linenav/pipeline/runtime/repeat_pipeline.hpp"
#include "linenav/pipeline/runtime/run_log.hpp"
#include "linenav/pipeline/runtime/status.hpp"
#include "linenav/pipeline/runtime/teach_session.hpp"

namespace linenav::usb {
class UsbContext;
class GamepadSupervisor;
}  // namespace linenav::usb

namespace linenav::pipeline {

struct DaemonDevices {
  std::unique_ptr<pioneer::Robot> robot;    // connected
  std::unique_ptr<camera::Camera> camera;
  sim::SimulatedRobot* simulated = nullptr;  // `robot` when it is the in-process simulated Pioneer
  std::optional<sim::WorldDesc> world;       // the simulated camera's world
  std::shared_ptr<usb::UsbContext> usb;
  std::shared_ptr<usb::GamepadSupervisor> gamepad;  // when gamepad.device is set
};

// The driver options the config asks for (command period, link timeout, reconnect, baud).
[[nodiscard]] pioneer::ArcosOptions arcosOptions(const core::DaemonConfig& config);
// The world a sim:WORLD camera address names (corridor when empty); nullopt for others.
[[nodiscard]] std::optional<sim::WorldDesc> simulatedWorld(const core::DaemonConfig& config);
// Opens and connects what the config names. With robot.port = sim: the simulated Pioneer
// starts at `start`, by default the simulated world's path start.
[[nodiscard]] DaemonDevices openDevices(const core::DaemonConfig& config, sim::SimPioneerOptions sim_options = {},
                                        std::optional<core::Pose2> start = std::nullopt);

class Daemon {
 public:
  Daemon(core::DaemonConfig config, DaemonDevices devices);
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  // One control-socket request: {"cmd": status|estop|release|idle|teach|repeat, ...}.
  [[nodiscard]] nlohmann::json handle(const nlohmann::json& request);

  // Each throws std::runtime_error saying why when the mode cannot start. A repeat with a
  // trace records every frame's way through the stages (diagnostics, tests).
  void startRepeat(const std::string& map_dir, std::shared_ptr<FrameTrace> trace = {});
  void startTeach(const std::string& dir);
  void idle();
  void estop(const std::string& detail);
  void release();

  [[nodiscard]] StatusSnapshot status() const;
  // What systemd's WATCHDOG=1 reports in idle and teach (repeat: its watchdog thread).
  [[nodiscard]] bool healthy() const;
  [[nodiscard]] std::string mode() const;

  // Fault injection for bench tests: the repeat pipeline's match stage sleeps d once.
  void injectStall(core::Duration d);

  [[nodiscard]] pioneer::Robot& robot() noexcept { return *devices_.robot; }

 private:
  enum class Mode : std::uint8_t { idle, teach, repeat };

  void supervise(std::stop_token stop);
  void latchLocked(FaultReason reason, const std::string& detail);
  void idleLocked(const std::string& event);
  void refuseWhenLatchedLocked(const char* what) const;
  [[nodiscard]] TeachDriver teachDriverLocked();

  core::DaemonConfig config_;
  DaemonDevices devices_;
  EstopLatch latch_store_;
  mutable std::mutex mutex_;
  Mode mode_ = Mode::idle;
  std::unique_ptr<Navigator> navigator_;
  std::unique_ptr<RepeatPipeline> pipeline_;
  std::unique_ptr<TeachSession> teach_;
  std::unique_ptr<RunLog> run_log_;  // the repeat's run directory (run_log.hpp)
  std::string map_;
  std::string recording_;
  std::string last_event_;
  std::optional<LatchRecord> latch_;
  core::Timestamp end_seen_{};  // when the repeat was first seen stopped at the end of the map
  std::uint64_t gamepad_estops_ = 0;
  std::uint64_t gamepad_releases_ = 0;
  core::Timestamp started_{};
  std::jthread supervisor_;
};

}  // namespace linenav::pipeline
