// The simulated Pioneer behind the real driver; see open_robot.hpp.
#include "linenav/drivers/sim/pioneer/open_robot.hpp"

namespace linenav::sim {

SimulatedRobot::SimulatedRobot(SimPioneerOptions sim_options, pioneer::ArcosOptions options)
    : sim_(SimulatedPioneer::onPty("", std::move(sim_options))),
      robot_(std::make_unique<pioneer::ArcosRobot>(sim_->address(), std::move(options))) {}

SimulatedRobot::~SimulatedRobot() { robot_->disconnect(); }

std::unique_ptr<pioneer::Robot> openRobot(const std::string& address, pioneer::ArcosOptions options,
                                          SimPioneerOptions sim_options) {
  if (address == "sim:" || address == "sim") {
    return std::make_unique<SimulatedRobot>(std::move(sim_options), std::move(options));
  }
  return std::make_unique<pioneer::ArcosRobot>(address, std::move(options));
}

}  // namespace linenav::sim
