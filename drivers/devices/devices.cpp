// SPDX-License-Identifier: MIT
// The device registry and openDevices; see devices.hpp.
#include "linenav/drivers/devices/devices.hpp"

#include <sys/stat.h>

#include "linenav/drivers/camera/aravis_camera.hpp"
#include "linenav/drivers/camera/v4l2_camera.hpp"
#include "linenav/drivers/pioneer/transport.hpp"
#include "linenav/drivers/usb/gamepad_supervisor.hpp"
#include "linenav/drivers/usb/libusb_gamepad.hpp"

namespace linenav::devices {

namespace {

// A device node that must exist when the daemon starts (stat only: nothing is opened).
std::string checkDeviceNode(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return "no such device on this machine";
  if (!S_ISCHR(st.st_mode)) return "not a character device";
  return {};
}

template <class Error, class F>
auto rethrowAs(const std::string& what, F&& f) {
  try {
    return f();
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(what + ": " + e.what());
  }
}

std::string forms(const auto& schemes) {
  std::string out;
  for (const auto& [name, s] : schemes) out += (out.empty() ? "" : ", ") + s.form;
  return out;
}

}  // namespace

const CameraScheme* DeviceRegistry::camera(const std::string& scheme) const {
  const auto it = cameras_.find(scheme);
  return it == cameras_.end() ? nullptr : &it->second;
}
const RobotScheme* DeviceRegistry::robot(const std::string& scheme) const {
  const auto it = robots_.find(scheme);
  return it == robots_.end() ? nullptr : &it->second;
}
const TeachDriverFactory* DeviceRegistry::teachDriver(const std::string& name) const {
  const auto it = teach_.find(name);
  return it == teach_.end() ? nullptr : &it->second;
}
std::string DeviceRegistry::cameraForms() const {
  return forms(cameras_);
}
std::string DeviceRegistry::robotForms() const {
  return forms(robots_);
}

DeviceRegistry realDevices() {
  DeviceRegistry r;
  const auto real = [](const std::string& uri, const camera::OpenOptions& o, OpenContext&) {
    return camera::openCamera(uri, o);
  };
  r.addCamera("aravis", {"aravis:ID-OR-IP",
                         [](const std::string& uri) {
                           (void)camera::parseAravisUri(uri);
                           return std::string();
                         },
                         real});
  r.addCamera("v4l2", {"v4l2:/dev/videoN",
                       [](const std::string& uri) {
                         const std::string device = camera::parseV4l2Uri(uri).device;
                         const std::string problem = checkDeviceNode(device);
                         return problem.empty() ? problem : device + ": " + problem;
                       },
                       real});
  r.addCamera("replay", {"replay:RECORDING-DIR",
                         [](const std::string& uri) {
                           const std::string dir = camera::parseCameraUri(uri).target;
                           struct stat st {};
                           if (dir.empty()) return std::string("expected replay:RECORDING-DIR");
                           if (::stat((dir + "/recording.yaml").c_str(), &st) != 0) {
                             return dir + ": no recording there (no recording.yaml)";
                           }
                           return std::string();
                         },
                         real});
  const auto arcos = [](const std::string& address, pioneer::ArcosOptions o, OpenContext&) {
    return std::unique_ptr<pioneer::Robot>(std::make_unique<pioneer::ArcosRobot>(address, std::move(o)));
  };
  r.addRobot("/", {"/dev/ttyS0, /dev/ttyUSB0 (serial)", checkDeviceNode, arcos});
  r.addRobot("tcp", {"tcp:HOST:PORT",
                     [](const std::string& address) {
                       const pioneer::TcpAddress a = pioneer::parseTcpAddress(address);
                       if (a.host.empty() || a.port == 0)
                         return "robot address '" + address + "': expected tcp:HOST:PORT";
                       return std::string();
                     },
                     arcos});
  return r;
}

std::string robotScheme(const std::string& address) {
  if (!address.empty() && address.front() == '/') return "/";
  const auto colon = address.find(':');
  return colon == std::string::npos ? std::string() : address.substr(0, colon);
}

std::string checkCameraAddress(const std::string& uri, const DeviceRegistry& registry,
                               const camera::OpenOptions& options) {
  try {
    const camera::CameraUri parsed = camera::parseCameraUri(uri);
    const CameraScheme* scheme = registry.camera(parsed.scheme);
    if (scheme == nullptr)
      return "unknown camera scheme '" + parsed.scheme + "' (known: " + registry.cameraForms() + ")";
    if (parsed.scheme == "aravis") {
      (void)camera::parseAravisUri(uri, options);  // the options take part in its checks
      return {};
    }
    return scheme->check ? scheme->check(uri) : std::string();
  } catch (const std::exception& e) {
    return e.what();
  }
}

std::string checkRobotAddress(const std::string& address, const DeviceRegistry& registry) {
  const std::string scheme = robotScheme(address);
  const RobotScheme* s = scheme.empty() ? nullptr : registry.robot(scheme);
  if (s == nullptr) return "expected one of " + registry.robotForms();
  try {
    return s->check ? s->check(address) : std::string();
  } catch (const std::exception& e) {
    return e.what();
  }
}

std::unique_ptr<camera::Camera> openCamera(const std::string& uri, const camera::OpenOptions& options,
                                           const DeviceRegistry& registry) {
  OpenContext context;
  context.camera_uri = uri;
  const camera::CameraUri parsed = camera::parseCameraUri(uri);
  const CameraScheme* scheme = registry.camera(parsed.scheme);
  if (scheme == nullptr) {
    throw camera::CameraError("camera address '" + uri + "': unknown scheme '" + parsed.scheme +
                              "' (known: " + registry.cameraForms() + ")");
  }
  return rethrowAs<camera::CameraError>("camera address '" + uri + "'",
                                        [&] { return scheme->open(uri, options, context); });
}

std::unique_ptr<pioneer::Robot> openRobot(const std::string& address, pioneer::ArcosOptions options,
                                          const DeviceRegistry& registry) {
  OpenContext context;
  const std::string problem = checkRobotAddress(address, registry);
  if (!problem.empty()) throw pioneer::RobotError("robot address '" + address + "': " + problem);
  return registry.robot(robotScheme(address))->open(address, std::move(options), context);
}

pioneer::ArcosOptions arcosOptions(const core::DaemonConfig& config) {
  pioneer::ArcosOptions o;
  o.baud = config.robot.baud;
  o.command_period = core::fromSeconds(config.robot.command_period_s);
  o.link_timeout = core::fromSeconds(config.robot.link_timeout_s);
  o.reconnect =
      config.robot.reconnect == "always" ? pioneer::ReconnectPolicy::kAlways : pioneer::ReconnectPolicy::kNever;
  o.io_cpu = config.robot.io_thread.cpu;
  o.io_priority = config.robot.io_thread.priority;
  return o;
}

camera::OpenOptions cameraOptions(const core::DaemonConfig& config) {
  camera::OpenOptions o;
  o.width = config.camera.width;
  o.height = config.camera.height;
  o.fps = config.camera.fps;
  o.calibration = config.camera.calibration;
  return o;
}

Devices openDevices(const core::DaemonConfig& config, const DeviceRegistry& registry) {
  Devices d;
  OpenContext context;
  context.camera_uri = config.camera.uri;

  const std::string robot_problem = checkRobotAddress(config.robot.port, registry);
  if (!robot_problem.empty()) throw DeviceError("robot.port = " + config.robot.port + ": " + robot_problem);
  const std::string camera_problem = checkCameraAddress(config.camera.uri, registry, cameraOptions(config));
  if (!camera_problem.empty()) throw DeviceError("camera.uri = " + config.camera.uri + ": " + camera_problem);

  d.robot = registry.robot(robotScheme(config.robot.port))->open(config.robot.port, arcosOptions(config), context);
  context.robot = d.robot.get();
  d.robot->connect();

  const CameraScheme* cam = registry.camera(camera::parseCameraUri(config.camera.uri).scheme);
  d.camera = rethrowAs<camera::CameraError>("camera address '" + config.camera.uri + "'", [&] {
    return cam->open(config.camera.uri, cameraOptions(config), context);
  });
  d.camera->start();

  if (!config.gamepad.device.empty()) {
    d.usb = std::make_shared<usb::UsbContext>();
    usb::TeleopConfig t;
    t.max_v = config.gamepad.max_v;
    t.max_omega = config.gamepad.max_omega;
    d.gamepad = usb::superviseGamepad(*d.usb, config.gamepad.device, t);
  }

  d.simulation = context.simulation;
  d.recording.source = config.camera.uri;
  if (d.simulation) d.simulation->describe(d.recording);
  if (config.teach.driver == "gamepad") {
    if (d.gamepad) {
      std::shared_ptr<usb::GamepadSupervisor> pad = d.gamepad;
      d.teach = [pad](core::Timestamp now) -> std::optional<core::VelocityCommand> { return pad->output(now).command; };
    } else {
      d.teach_problem = "teach.driver = gamepad but gamepad.device is empty: no one could drive the robot";
    }
  } else if (const TeachDriverFactory* f = registry.teachDriver(config.teach.driver)) {
    try {
      d.teach = (*f)(config, context);
    } catch (const DeviceError& e) {
      d.teach_problem = e.what();
    }
  } else {
    d.teach_problem = "teach.driver = " + config.teach.driver + ": not available in this build";
  }
  return d;
}

}  // namespace linenav::devices
