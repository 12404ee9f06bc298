// SPDX-License-Identifier: MIT
// The simulated Pioneer as a pioneer::Robot: the simulator started in-process on a pty and
// reached through the real ArcosRobot driver, so everything above it runs the real code
// path. drivers/devices opens it for the robot address "sim:" (every robot address is
// dispatched there, docs/architecture.md "Device addresses").
#pragma once

#include <memory>
#include <string>

#include "linenav/drivers/pioneer/arcos_robot.hpp"
#include "linenav/drivers/pioneer/robot.hpp"
#include "linenav/drivers/sim/pioneer/sim_pioneer.hpp"

namespace linenav::sim {

// A Robot backed by an in-process simulated Pioneer; the simulator's ground truth stays
// reachable for the simulated camera and for tests.
class SimulatedRobot final : public pioneer::Robot {
 public:
  SimulatedRobot(SimPioneerOptions sim_options, pioneer::ArcosOptions options);
  ~SimulatedRobot() override;

  void connect() override { robot_->connect(); }
  void disconnect() noexcept override { robot_->disconnect(); }
  void command(core::VelocityCommand cmd) noexcept override { robot_->command(cmd); }
  void commandWheels(double left, double right) noexcept override { robot_->commandWheels(left, right); }
  void stop() noexcept override { robot_->stop(); }
  void emergencyStop() noexcept override { robot_->emergencyStop(); }
  void enableMotors(bool on) noexcept override { robot_->enableMotors(on); }
  [[nodiscard]] pioneer::RobotState state() const noexcept override { return robot_->state(); }
  [[nodiscard]] pioneer::RobotIdentity identity() const override { return robot_->identity(); }

  [[nodiscard]] SimulatedPioneer& simulator() noexcept { return *sim_; }
  [[nodiscard]] const SimulatedPioneer& simulator() const noexcept { return *sim_; }

 private:
  std::unique_ptr<SimulatedPioneer> sim_;  // declared first: outlives the driver
  std::unique_ptr<pioneer::ArcosRobot> robot_;
};

}  // namespace linenav::sim
