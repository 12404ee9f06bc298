// SPDX-License-Identifier: MIT
// The repeat phase as the design card's threaded pipeline (DESIGN.md, "The data path"):
//
//   [acquire] --FrameRef--> [extract] --features slot--> [match] --Command--> [control] -> robot
//                                 [watchdog] judges heartbeats, deadlines, camera, robot
//
// - Each stage is one thread, pinned and optionally SCHED_FIFO from PipelineConfig.
// - Stages talk only through core::SpscRing. Frames live in a core::FramePool and feature
//   sets in a fixed array of slots; each comes back to its producer through a return ring,
//   so the steady state copies no image and allocates no buffer between stages.
// - Vision stages take the freshest item (stale ones are skipped, counted and returned).
// - Every item carries its frame's capture time; the control stage sends a command only
//   before capture + deadline (control::SafetyGate), else counts a miss.
// - The watchdog thread (watchdog.hpp) holds the robot at zero velocity when no fresh
//   command came within the deadline and latches an emergency stop (motors off) on a stall,
//   persistent misses, camera or robot loss or localization lost for longer than
//   pipeline.lost_latch_s. A shorter loss only holds the robot: the navigator stops it on
//   the first lost frame and re-runs initial localization, which regains a sound path within
//   a few frames (the offline loop of #5 relies on that too). A loss while the obstacle
//   governor reports something in the robot's way counts only from when the way cleared
//   (the loss-while-obstructed rule, obstacle_stage.hpp: a person in front may hide the
//   view; the robot waits stopped, and moves again only once re-localized).
// - The latch is the daemon's EstopLatch (estop_latch.hpp), shared with every other source
//   of a stop: the watchdog stops the robot (Robot::emergencyStop) and trips it; the control
//   stage sends nothing while it is tripped. Without a daemon (linenav profile) the pipeline
//   owns a latch of its own and release() clears it.
//
// Robot::command() is called from two threads here, and from nowhere else in the pipeline:
// the control stage (the navigator's command as the obstacle governor lowered it, only when
// the latch is not tripped and the command is inside its deadline: control::SafetyGate) and
// the watchdog (zero velocity, the
// hold). Both run only between start() and stop(), which only the daemon's operator
// commands (repeat, resume) and stops call.
#pragma once

#include <array>
#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "linenav/control/safety_gate.hpp"
#include "linenav/core/config.hpp"
#include "linenav/core/frame_pool.hpp"
#include "linenav/core/latency_histogram.hpp"
#include "linenav/core/seqlock.hpp"
#include "linenav/core/spsc_ring.hpp"
#include "linenav/core/thread.hpp"
#include "linenav/drivers/camera/camera.hpp"
#include "linenav/drivers/pioneer/robot.hpp"
#include "linenav/pipeline/features/features.hpp"
#include "linenav/pipeline/map/navigator.hpp"
#include "linenav/pipeline/runtime/estop_latch.hpp"
#include "linenav/pipeline/runtime/frame_trace.hpp"
#include "linenav/pipeline/runtime/live_view.hpp"
#include "linenav/pipeline/runtime/obstacle_stage.hpp"
#include "linenav/pipeline/runtime/slot_handoff.hpp"
#include "linenav/pipeline/runtime/status.hpp"
#include "linenav/pipeline/runtime/watchdog.hpp"

namespace linenav::pipeline {

// What the match stage publishes about navigation for status (seqlocked).
struct NavPublished {
  int I_P = -1;
  int I_N = -1;
  int I_NN = -1;
  int n_a_N = 0;
  int n_a_N_NN = 0;
  NavState state = NavState::initializing;
  bool bridging = false;  // rotating in place through a loss in a turn (navigation.bridge_*)
  int bridges = 0;
  double v = 0.0;
  double omega = 0.0;
};

class RepeatPipeline {
 public:
  // Borrows the camera, robot, navigator and latch; they must outlive the pipeline. Without
  // a latch the pipeline keeps one of its own (in memory), which release() clears.
  RepeatPipeline(const core::DaemonConfig& config, camera::Camera& camera, pioneer::Robot& robot, Navigator& navigator,
                 EstopLatch* latch = nullptr);
  ~RepeatPipeline();
  RepeatPipeline(const RepeatPipeline&) = delete;
  RepeatPipeline& operator=(const RepeatPipeline&) = delete;

  // Records every frame's way through the stages into `trace` (diagnostics); set before
  // start(). Empty: no trace.
  void setTrace(std::shared_ptr<FrameTrace> trace) noexcept { trace_ = std::move(trace); }
  // Publishes every frame into `view` while it is wanted (live_view.hpp); set before start().
  // The slot must be of the camera's size and outlive the pipeline. Throws std::invalid_argument
  // for another size.
  void setLiveView(ViewSlot* view);

  void start();
  // Stops every thread and leaves the robot at zero velocity.
  void stop();

  // Only for a pipeline that owns its latch (no daemon): clears a latched stop, re-runs
  // initial localization and enables the motors again, so driving resumes. The daemon never
  // calls it: its release() stops the pipeline, and only `resume` starts a new one.
  void release();

  // Fault injection for bench tests: the match stage sleeps this long once.
  void injectStall(core::Duration d) noexcept { stall_ns_.store(d.count(), std::memory_order_release); }

  [[nodiscard]] StatusSnapshot status() const;
  [[nodiscard]] bool healthy() const noexcept { return healthy_.load(std::memory_order_acquire); }
  [[nodiscard]] bool latched() const noexcept { return latch_->tripped(); }
  [[nodiscard]] FaultReason faultReason() const noexcept { return latch_->reason(); }
  [[nodiscard]] const core::LatencyHistogram& endToEnd() const noexcept { return end_to_end_; }
  [[nodiscard]] const core::LatencyHistogram& stageLatency(Stage s) const noexcept {
    return stage_latency_[static_cast<std::size_t>(s)];
  }
  [[nodiscard]] std::uint64_t frames() const noexcept { return frames_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t deadlineMisses() const noexcept { return misses_.load(std::memory_order_relaxed); }
  [[nodiscard]] int longestMissRun() const noexcept { return longest_miss_run_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t drops() const noexcept;
  [[nodiscard]] std::uint64_t skipped() const noexcept;
  [[nodiscard]] std::uint64_t commandsSent() const noexcept { return sent_.load(std::memory_order_relaxed); }
  [[nodiscard]] const core::LatencyHistogram& periodJitter() const noexcept { return period_jitter_; }

 private:
  static constexpr std::size_t kFeatureSlots = 4;

  // What comes with a feature set from extract to match (the set itself stays in its slot).
  struct FeaturesMeta {
    std::uint32_t skipped = 0;  // frames skipped by extract for this one
    core::Timestamp capture{};
    core::Timestamp acquired{};
    core::Timestamp extracted{};
    bool view_image = false;  // view_images_[slot] holds this frame (a viewer wanted it)
  };
  struct CommandItem {
    core::VelocityCommand command;
    core::Timestamp capture{};
    core::Timestamp matched{};
    bool stop = false;    // the navigator asks for a stop (end of map)
    bool moving = false;  // tracked while navigating (not an initial localization frame)
  };

  void acquireLoop(std::stop_token stop);
  void extractLoop(std::stop_token stop);
  void matchLoop(std::stop_token stop);
  void controlLoop(std::stop_token stop);
  void watchdogLoop(std::stop_token stop);
  void beat(Stage s) noexcept;

  core::DaemonConfig config_;
  camera::Camera& camera_;
  pioneer::Robot& robot_;
  Navigator& navigator_;
  std::unique_ptr<EstopLatch> own_latch_;  // when no latch was given
  EstopLatch* latch_;

  core::FramePool pool_;
  core::SpscRing<core::FrameRef> frames_ring_;
  SlotHandoff<features::Features, FeaturesMeta, kFeatureSlots> features_;  // extract -> match
  core::SpscRing<CommandItem> commands_ring_;
  control::SafetyGate gate_;
  // The obstacle governor (obstacle_stage.hpp), control thread only; empty when
  // obstacle.enabled is false. What it did last, for status.
  std::optional<control::ObstacleGovernor> governor_;
  std::size_t sonar_count_ = 0;
  core::Seqlock<ObstaclePublished> obstacle_;

  std::array<std::atomic<std::int64_t>, kStageCount> heartbeat_ns_{};
  std::array<core::LatencyHistogram, kStageCount> stage_latency_{};
  core::LatencyHistogram end_to_end_;
  core::LatencyHistogram period_jitter_;
  std::atomic<std::int64_t> last_frame_ns_{0};
  std::atomic<std::int64_t> last_command_capture_ns_{0};
  std::atomic<std::uint64_t> frames_{0};
  std::atomic<std::uint64_t> sent_{0};
  std::atomic<std::uint64_t> misses_{0};
  std::atomic<int> consecutive_misses_{0};
  std::atomic<int> longest_miss_run_{0};
  std::atomic<bool> localization_lost_{false};
  std::atomic<std::int64_t> lost_since_ns_{0};  // capture time of the first frame of the loss
  std::atomic<std::uint64_t> losses_{0};
  std::atomic<bool> healthy_{true};
  std::atomic<bool> hold_{false};
  // The forward speed last handed to the robot (control stage, zero on the watchdog's hold),
  // reported to the navigator before each frame (Navigator::noteSentSpeed).
  std::atomic<double> sent_v_{0.0};
  std::atomic<std::int64_t> stall_ns_{0};
  std::atomic<bool> navigator_restart_pending_{false};  // set by release(), done by match
  core::Seqlock<NavPublished> nav_;                     // for status (a normal-priority reader)
  // The navigation state alone for the watchdog: an atomic, because the watchdog runs above
  // the match stage and must never wait for it in the middle of a seqlock write.
  std::atomic<NavState> nav_state_{NavState::initializing};
  core::Timestamp started_{};
  std::shared_ptr<FrameTrace> trace_;
  ViewSlot* view_ = nullptr;                        // the live view, when set
  std::array<cv::Mat, kFeatureSlots> view_images_;  // per features slot: its frame, for the view

  std::jthread acquire_;
  std::jthread extract_;
  std::jthread match_;
  std::jthread control_;
  std::jthread watchdog_;
};

}  // namespace linenav::pipeline
