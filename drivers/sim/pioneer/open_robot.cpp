// SPDX-License-Identifier: MIT
// The simulated Pioneer behind the real driver; see open_robot.hpp.
#include "linenav/drivers/sim/pioneer/open_robot.hpp"

namespace linenav::sim {

SimulatedRobot::SimulatedRobot(SimPioneerOptions sim_options, pioneer::ArcosOptions options)
    : sim_(SimulatedPioneer::onPty("", std::move(sim_options))),
      robot_(std::make_unique<pioneer::ArcosRobot>(sim_->address(), std::move(options))) {}

SimulatedRobot::~SimulatedRobot() {
  robot_->disconnect();
}

}  // namespace linenav::sim
