// SPDX-License-Identifier: MIT
// What `linenavd --check` adds to the config's own validation, without opening a device:
// the addresses' form against the registry (camera scheme, robot port form, gamepad
// address), device nodes and files that must exist (stat only), and the rules between
// fields that the daemon would otherwise only meet when it starts or teaches
// (teach.driver = path needs the simulated robot and camera).
#pragma once

#include <string>
#include <vector>

#include "linenav/core/config.hpp"
#include "linenav/drivers/devices/devices.hpp"

namespace linenav::devices {

struct ConfigProblem {
  std::string key;    // e.g. robot.port
  std::string value;  // as configured
  std::string what;
};

[[nodiscard]] std::vector<ConfigProblem> checkDevices(const core::DaemonConfig& config, const DeviceRegistry& registry);

// loadConfig(path) and then checkDevices: throws core::ConfigError for the first problem,
// in the config's format ("FILE:LINE: key = value: what").
[[nodiscard]] core::DaemonConfig checkConfigFile(const std::string& path, const DeviceRegistry& registry);

}  // namespace linenav::devices
