// SPDX-License-Identifier: MIT
// Every device linenav drives, opened from its address in one place: the camera, the robot,
// the gamepad and the teach driver, handed out as their interfaces (camera::Camera,
// pioneer::Robot, usb::GamepadSupervisor, TeachDriver), so the daemon and the tools never
// name a driver, real or simulated.
//
// A DeviceRegistry maps address schemes to factories. realDevices() knows the real drivers:
//   cameras  aravis:ID-OR-IP[?k=v...], v4l2:/dev/videoN[?k=v...], replay:RECORDING-DIR
//   robots   /dev/... (serial ARCOS), tcp:HOST:PORT (ARCOS over TCP)
// Stand-ins register their schemes on top (drivers/devices/simulated.hpp adds sim:WORLD
// and sim:), and only that registration links the simulator. A device that is simulated
// shares a SimulationControl with the others of its set, which is the one window the rest
// of the code has onto the simulation.
//
// Lifecycle: openDevices() returns the robot connected and the camera started (both
// interfaces' own lifecycles); dropping the Devices stops and closes them, camera first.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "linenav/core/clock.hpp"
#include "linenav/core/config.hpp"
#include "linenav/core/types.hpp"
#include "linenav/drivers/camera/camera.hpp"
#include "linenav/drivers/camera/recording.hpp"
#include "linenav/drivers/pioneer/arcos_robot.hpp"
#include "linenav/drivers/pioneer/robot.hpp"

namespace linenav::usb {
class UsbContext;
class GamepadSupervisor;
}  // namespace linenav::usb

namespace linenav::devices {

class DeviceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Who drives the robot in teach mode: the command for `now`, or nothing once the run is over.
using TeachDriver = std::function<std::optional<core::VelocityCommand>(core::Timestamp now)>;

// The simulated robot's ground truth, measured on the simulator's side of the serial line:
// what the wheels really do (status shows it next to what the driver believes).
struct SimulatedRobotTruth {
  core::Pose2 pose;                 // true pose in the world
  core::VelocityCommand velocity;   // actual (v, omega)
  core::VelocityCommand commanded;  // the setpoint the simulator last received
  bool motors_enabled = false;
  std::uint64_t estops = 0;          // E_STOPs received
  std::uint64_t commands = 0;        // commands received
  core::Timestamp estop_received{};  // of the latest E_STOP; epoch when none
};

// What a simulated device set offers beyond the device interfaces.
class SimulationControl {
 public:
  virtual ~SimulationControl() = default;
  // The simulated world the camera renders; empty when the camera is not simulated.
  [[nodiscard]] virtual std::string world() const = 0;
  // The simulated robot's ground truth; nothing when the robot is not simulated.
  [[nodiscard]] virtual std::optional<SimulatedRobotTruth> robotTruth() const = 0;
  // The simulated robot's true pose; nothing when the robot is not simulated.
  [[nodiscard]] std::optional<core::Pose2> truePose() const {
    const std::optional<SimulatedRobotTruth> t = robotTruth();
    return t ? std::optional<core::Pose2>(t->pose) : std::nullopt;
  }
  // What a recording made with this set says of its source (world, camera mount).
  virtual void describe(camera::RecordingMeta& meta) const = 0;
};

// What a factory sees of the set being opened (the robot is opened before the camera, both
// before the teach driver).
struct OpenContext {
  std::string camera_uri;                         // the set's camera (a sim: robot starts on its path)
  pioneer::Robot* robot = nullptr;                // once opened
  std::shared_ptr<SimulationControl> simulation;  // created by the first simulated device
};

// A problem with an address, found without opening anything; empty = well formed.
using AddressCheck = std::function<std::string(const std::string& address)>;

struct CameraScheme {
  std::string form;  // e.g. "sim:WORLD", for messages
  AddressCheck check;
  std::function<std::unique_ptr<camera::Camera>(const std::string& uri, const camera::OpenOptions& options,
                                                OpenContext& context)>
      open;
};

struct RobotScheme {
  std::string form;  // e.g. "tcp:HOST:PORT"
  AddressCheck check;
  std::function<std::unique_ptr<pioneer::Robot>(const std::string& address, pioneer::ArcosOptions options,
                                                OpenContext& context)>
      open;  // not connected yet
};

// teach.driver other than "gamepad": a driver for the opened set, or a DeviceError saying
// why this set cannot be driven that way.
using TeachDriverFactory = std::function<TeachDriver(const core::DaemonConfig& config, OpenContext& context)>;

class DeviceRegistry {
 public:
  void addCamera(const std::string& scheme, CameraScheme s) { cameras_[scheme] = std::move(s); }
  // Robot addresses are "scheme:rest", or an absolute path: the scheme "/" (serial).
  void addRobot(const std::string& scheme, RobotScheme s) { robots_[scheme] = std::move(s); }
  void addTeachDriver(const std::string& name, TeachDriverFactory f) { teach_[name] = std::move(f); }

  // nullptr when the scheme is not registered.
  [[nodiscard]] const CameraScheme* camera(const std::string& scheme) const;
  [[nodiscard]] const RobotScheme* robot(const std::string& scheme) const;
  [[nodiscard]] const TeachDriverFactory* teachDriver(const std::string& name) const;
  // "aravis:ID-OR-IP, replay:RECORDING-DIR, ..." for messages.
  [[nodiscard]] std::string cameraForms() const;
  [[nodiscard]] std::string robotForms() const;

 private:
  std::map<std::string, CameraScheme> cameras_;
  std::map<std::string, RobotScheme> robots_;
  std::map<std::string, TeachDriverFactory> teach_;
};

// The real drivers only.
[[nodiscard]] DeviceRegistry realDevices();

// The scheme of a robot address: "/" for a serial device path, else the text before ':'
// (empty when there is none).
[[nodiscard]] std::string robotScheme(const std::string& address);

// A problem with either address's form (and, for device nodes, that the node exists),
// found without opening anything; empty when it is fine.
[[nodiscard]] std::string checkCameraAddress(const std::string& uri, const DeviceRegistry& registry,
                                             const camera::OpenOptions& options = {});
[[nodiscard]] std::string checkRobotAddress(const std::string& address, const DeviceRegistry& registry);

// One device by its address. Throw camera::CameraError / pioneer::RobotError naming the
// address. The camera is open, not started; the robot is not connected.
[[nodiscard]] std::unique_ptr<camera::Camera> openCamera(const std::string& uri, const camera::OpenOptions& options,
                                                         const DeviceRegistry& registry);
[[nodiscard]] std::unique_ptr<pioneer::Robot> openRobot(const std::string& address, pioneer::ArcosOptions options,
                                                        const DeviceRegistry& registry);

// The driver options robot.* asks for (command period, link timeout, reconnect, baud, the
// I/O thread's CPU and priority).
[[nodiscard]] pioneer::ArcosOptions arcosOptions(const core::DaemonConfig& config);
// The open options camera.* asks for.
[[nodiscard]] camera::OpenOptions cameraOptions(const core::DaemonConfig& config);

// Members are destroyed bottom up: whatever borrows the robot or the camera goes first.
struct Devices {
  std::unique_ptr<pioneer::Robot> robot;   // connected
  std::unique_ptr<camera::Camera> camera;  // started
  std::shared_ptr<usb::UsbContext> usb;    // when gamepad.device is set
  std::shared_ptr<usb::GamepadSupervisor> gamepad;
  std::shared_ptr<SimulationControl> simulation;  // when a device is simulated
  TeachDriver teach;                              // teach.driver's; empty when this set cannot be driven so
  std::string teach_problem;                      // why `teach` is empty
  // What a recording made with this set says of its source: source, world, camera mount.
  camera::RecordingMeta recording;
};

// Opens, connects and starts what the config names. Throws DeviceError (or the device's own
// error) naming the key and the address at fault; nothing stays open then.
[[nodiscard]] Devices openDevices(const core::DaemonConfig& config, const DeviceRegistry& registry);

}  // namespace linenav::devices
