// SPDX-License-Identifier: MIT
// The simulated devices' registration, the one place outside drivers/sim that names them:
//   camera sim:WORLD  the rendered world (corridor when WORLD is empty), seen from the
//                     simulated robot's true pose when the robot is sim:, else from the
//                     world's path start
//   robot  sim:       the simulated Pioneer on a pty behind the real ArcosRobot driver,
//                     standing at the start of the sim: camera's path
//   teach.driver = path  pure pursuit along that path (sim::pursue), needs both
// allDevices() is what linenavd and the linenav tool open devices through: the real drivers
// and these.
#pragma once

#include <optional>

#include "linenav/drivers/devices/devices.hpp"
#include "linenav/drivers/sim/pioneer/sim_pioneer.hpp"

namespace linenav::devices {

struct SimulationOptions {
  sim::SimPioneerOptions pioneer;    // its start is replaced by `start` or the path start
  std::optional<core::Pose2> start;  // where the simulated robot stands; default the path start
  double teach_lookahead = 1.0;      // m, the scripted driver's: a smooth operator
};

void addSimulatedDevices(DeviceRegistry& registry, const SimulationOptions& options = {});

// realDevices() plus the simulated ones.
[[nodiscard]] DeviceRegistry allDevices(const SimulationOptions& options = {});

// The simulated Pioneer of a set opened through this registration (tests inject faults and
// read what it received); nullptr when the robot is not simulated.
[[nodiscard]] sim::SimulatedPioneer* simulatedPioneer(const SimulationControl* simulation);

}  // namespace linenav::devices
