// SPDX-License-Identifier: MIT
// The hardware-in-the-loop bench on one machine: the simulated Pioneer on a pty reached by
// the real ArcosRobot driver, and the simulated camera rendering the world from the
// simulated robot's ground truth. linenavd (with sim: addresses), `linenav profile` and the
// bench tests wire it the same way through these helpers.
//
// Optionally every motion command the driver writes to the pty is logged with the time its
// write returned (WireLog), so a profile can end "end-to-end" where the command really left
// for the robot rather than where the pipeline handed it to the driver.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "linenav/core/clock.hpp"
#include "linenav/drivers/camera/camera.hpp"
#include "linenav/drivers/pioneer/arcos_robot.hpp"
#include "linenav/drivers/pioneer/transport.hpp"
#include "linenav/drivers/sim/camera/sim_camera.hpp"
#include "linenav/drivers/sim/pioneer/open_robot.hpp"
#include "linenav/drivers/sim/world.hpp"

namespace linenav::sim {

// Simulated Pioneer options for a robot standing where the world's taught path starts,
// its sonar hearing the world's walls, furniture and people (unless options.obstacles
// already holds some).
[[nodiscard]] SimPioneerOptions pioneerAtPathStart(const WorldDesc& world, SimPioneerOptions options = {});

// A simulated camera that renders `world` from `robot`'s ground truth, with the people set
// on the simulator (SimulatedPioneer::setPeople) in view (the robot must outlive the camera).
[[nodiscard]] std::unique_ptr<camera::Camera> cameraFollowing(const WorldDesc& world, SimulatedRobot& robot,
                                                              SimCameraOptions options = {});

// One write of a motion command packet (VEL, RVEL or VEL2) as the driver made it.
struct WireWrite {
  core::Timestamp start{};   // write() called
  core::Timestamp end{};     // write() returned: the bytes are in the line's output queue
  std::uint8_t command = 0;  // pioneer::command::kVel, kRVel or kVel2
  std::int16_t value = 0;    // the packet's integer argument
  bool ok = false;           // the write succeeded
};

// Motion writes, appended by the driver's I/O thread into storage reserved up front (no
// allocation on the I/O path); when full, further writes are only counted.
class WireLog {
 public:
  explicit WireLog(std::size_t capacity) : writes_(capacity) {}
  // Single writer (the driver's I/O thread).
  void append(const WireWrite& w) noexcept;
  // Entries [0, size()) are complete; safe to read from any thread.
  [[nodiscard]] std::size_t size() const noexcept { return size_.load(std::memory_order_acquire); }
  [[nodiscard]] const WireWrite& operator[](std::size_t i) const noexcept { return writes_[i]; }
  [[nodiscard]] std::uint64_t overflowed() const noexcept { return overflow_.load(std::memory_order_relaxed); }

 private:
  std::vector<WireWrite> writes_;
  std::atomic<std::size_t> size_{0};
  std::atomic<std::uint64_t> overflow_{0};
};

// A Transport that forwards to another and logs its motion command writes.
class WireTap final : public pioneer::Transport {
 public:
  WireTap(std::unique_ptr<pioneer::Transport> inner, std::shared_ptr<WireLog> log)
      : inner_(std::move(inner)), log_(std::move(log)) {}
  [[nodiscard]] pioneer::IoResult read(std::span<std::uint8_t> buffer, core::Duration timeout) noexcept override {
    return inner_->read(buffer, timeout);
  }
  [[nodiscard]] pioneer::IoResult write(std::span<const std::uint8_t> bytes, core::Duration timeout) noexcept override;
  void discardInput() noexcept override { inner_->discardInput(); }
  [[nodiscard]] const std::string& address() const noexcept override { return inner_->address(); }

 private:
  std::unique_ptr<pioneer::Transport> inner_;
  std::shared_ptr<WireLog> log_;
};

struct SimBenchOptions {
  SimPioneerOptions pioneer;  // its start pose is replaced by the path start unless keep_start
  bool keep_start = false;
  pioneer::ArcosOptions arcos;
  SimCameraOptions camera;
  // Log motion writes on the wire (WireLog of this many entries); 0: no tap.
  std::size_t wire_log_capacity = 0;
};

// The simulated robot (connected) and the camera following it, in the order they must be
// torn down (camera first). Throws pioneer::RobotError when the driver cannot connect.
class SimBench {
 public:
  // Robot at the world's path start (unless keep_start) and a camera following it.
  SimBench(const WorldDesc& world, const SimBenchOptions& options = {});
  // Robot only, at options.pioneer.start (e.g. behind a recording's replay).
  explicit SimBench(const SimBenchOptions& options);
  ~SimBench();
  SimBench(const SimBench&) = delete;
  SimBench& operator=(const SimBench&) = delete;

  [[nodiscard]] SimulatedRobot& robot() noexcept { return *robot_; }
  // The camera following the robot; nullptr for a robot-only bench.
  [[nodiscard]] camera::Camera* camera() noexcept { return camera_.get(); }
  // The motion writes on the wire, or nullptr without a tap.
  [[nodiscard]] const WireLog* wire() const noexcept { return wire_.get(); }
  // Conversion factors of the robot that answered (to compare commands with the wire).
  [[nodiscard]] const pioneer::ModelParams& model() const noexcept { return model_; }

 private:
  void connect(SimPioneerOptions sim_options, pioneer::ArcosOptions arcos, std::size_t wire_log_capacity);

  std::shared_ptr<WireLog> wire_;
  std::unique_ptr<SimulatedRobot> robot_;
  std::unique_ptr<camera::Camera> camera_;
  pioneer::ModelParams model_;
};

}  // namespace linenav::sim
