// SPDX-License-Identifier: MIT
// Device address and cross-field checks for `linenavd --check`; see check.hpp.
#include "linenav/drivers/devices/check.hpp"

#include <sys/stat.h>

#include "linenav/core/yaml_reader.hpp"
#include "linenav/drivers/usb/libusb_gamepad.hpp"

namespace linenav::devices {

std::vector<ConfigProblem> checkDevices(const core::DaemonConfig& config, const DeviceRegistry& registry) {
  std::vector<ConfigProblem> out;
  const auto add = [&out](std::string key, std::string value, std::string what) {
    if (!what.empty()) out.push_back({std::move(key), std::move(value), std::move(what)});
  };
  add("camera.uri", config.camera.uri, checkCameraAddress(config.camera.uri, registry, cameraOptions(config)));
  add("robot.port", config.robot.port, checkRobotAddress(config.robot.port, registry));
  if (!config.gamepad.device.empty()) {
    try {
      (void)usb::parseGamepadUri(config.gamepad.device);
    } catch (const std::exception& e) {
      add("gamepad.device", config.gamepad.device, e.what());
    }
  }
  if (!config.camera.calibration.empty()) {
    struct stat st {};
    if (::stat(config.camera.calibration.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) {
      add("camera.calibration", config.camera.calibration, "no such file");
    }
  }
  if (config.teach.driver != "gamepad") {
    if (registry.teachDriver(config.teach.driver) == nullptr) {
      add("teach.driver", config.teach.driver, "not available in this build");
    } else if (config.teach.driver == "path" &&
               (robotScheme(config.robot.port) != "sim" || config.camera.uri.rfind("sim:", 0) != 0)) {
      add("teach.driver", config.teach.driver,
          "drives the simulated world's path: needs robot.port = sim: and camera.uri = sim:WORLD");
    }
  }
  return out;
}

core::DaemonConfig checkConfigFile(const std::string& path, const DeviceRegistry& registry) {
  core::DaemonConfig config = core::loadConfig(path);
  const std::vector<ConfigProblem> problems = checkDevices(config, registry);
  if (problems.empty()) return config;
  const ConfigProblem& p = problems.front();
  // The line of the key, when the file gives it (a default value has none).
  std::string where = path;
  const core::YamlReader root = core::YamlReader::fromFile(path);
  const auto dot = p.key.find('.');
  const YAML::Node& top = root.node();
  const YAML::Node section = top[p.key.substr(0, dot)];
  if (section && section.IsMap()) {
    const YAML::Node value = section[p.key.substr(dot + 1)];
    if (value && value.Mark().line >= 0) {
      where += ':';  // not ":" + std::string: GCC 12 -O3's bogus -Wrestrict (GCC bug 105329)
      where += std::to_string(value.Mark().line + 1);
    }
  }
  throw core::ConfigError(where + ": " + p.key + " = " + p.value + ": " + p.what);
}

}  // namespace linenav::devices
