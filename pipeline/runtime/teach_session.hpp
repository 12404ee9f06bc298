// SPDX-License-Identifier: MIT
// Teach mode as threads (DESIGN.md: "acquisition plus a recorder stage"):
//
//   [acquire] --ring<TeachItem>--> [recorder] --> DIR/frames/NNNNNN.png + DIR/index.csv
//   [drive]   teleoperation (gamepad) or a scripted driver --> robot
//
// - acquire grabs into a core::FramePool slot, keeps one frame per 1/record_hz, stamps it
//   with the robot's odometry and velocity and hands it to the recorder; it never waits
//   for the disk: a full ring drops the frame (counted).
// - recorder takes the frames in order and writes them with a durable
//   camera::RecordingWriter (each frame fsynced and renamed into place before its index row
//   is appended and fsynced). It is the pool's only releaser. It is off the control path:
//   driving never waits for it.
// - drive runs at drive_hz and sends the driver's command; a driver that returns nothing
//   has finished (the scripted path's end): the robot is stopped.
//
// Crash survival: start() writes DIR/recording.partial.yaml (what recording.yaml will say,
// without the frame count) before the first frame. finish() writes recording.yaml and
// removes the partial header. After a crash the directory has the header, the frames and
// an index whose rows all have their frame (the last row may be torn); RecordingReader
// still refuses it as incomplete, and recoverRecording() (`linenav record recover DIR`)
// keeps every whole row, drops a torn one and stray frames, and writes recording.yaml.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "linenav/core/config.hpp"
#include "linenav/core/frame_pool.hpp"
#include "linenav/core/seqlock.hpp"
#include "linenav/core/spsc_ring.hpp"
#include "linenav/drivers/camera/camera.hpp"
#include "linenav/drivers/camera/recording.hpp"
#include "linenav/drivers/pioneer/robot.hpp"

namespace linenav::pipeline {

// The command for `now`, or nothing once the teach run is over.
using TeachDriver = std::function<std::optional<core::VelocityCommand>(core::Timestamp now)>;

struct TeachSessionOptions {
  std::string dir;
  double record_hz = 10.0;
  double drive_hz = 20.0;
  camera::RecordingMeta meta;  // source, world, intrinsics, mount; frames and date are filled in
  int pool_slots = 16;
  int ring_capacity = 16;  // power of two
  core::StageThreadConfig acquire;
  core::StageThreadConfig recorder;
  core::StageThreadConfig drive;
};

class TeachSession {
 public:
  // Creates DIR and its partial header; throws camera::RecordingError when DIR already
  // holds a recording or cannot be written. Borrows camera and robot.
  TeachSession(TeachSessionOptions options, camera::Camera& camera, pioneer::Robot& robot, TeachDriver driver);
  ~TeachSession();
  TeachSession(const TeachSession&) = delete;
  TeachSession& operator=(const TeachSession&) = delete;

  void start();
  // Stops the threads and the robot, writes the frames still queued and recording.yaml.
  // Returns the number of frames in the recording. Idempotent.
  std::int64_t finish();

  [[nodiscard]] bool driverDone() const noexcept { return driver_done_.load(std::memory_order_acquire); }
  [[nodiscard]] bool failed() const noexcept { return failed_.load(std::memory_order_acquire); }
  [[nodiscard]] std::string error() const;
  [[nodiscard]] std::uint64_t framesWritten() const noexcept { return written_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t framesGrabbed() const noexcept { return grabbed_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t drops() const noexcept;
  [[nodiscard]] core::Timestamp lastFrame() const noexcept {
    return core::fromNs(last_frame_ns_.load(std::memory_order_acquire));
  }
  [[nodiscard]] core::VelocityCommand lastCommand() const noexcept { return command_.load(); }
  [[nodiscard]] const std::string& dir() const noexcept { return options_.dir; }

 private:
  struct TeachItem {
    core::FrameRef frame;
    camera::RecordingRow row;
  };
  struct ErrorText {
    std::array<char, 200> text{};
  };

  void acquireLoop(std::stop_token stop);
  void recorderLoop(std::stop_token stop);
  void driveLoop(std::stop_token stop);
  bool writeOne();

  TeachSessionOptions options_;
  camera::Camera& camera_;
  pioneer::Robot& robot_;
  TeachDriver driver_;
  camera::RecordingWriter writer_;
  core::FramePool pool_;
  core::SpscRing<TeachItem> ring_;
  std::atomic<std::uint64_t> written_{0};
  std::atomic<std::uint64_t> grabbed_{0};
  std::atomic<std::uint64_t> queue_drops_{0};
  std::atomic<std::int64_t> last_frame_ns_{0};
  std::atomic<bool> driver_done_{false};
  std::atomic<bool> failed_{false};
  core::Seqlock<ErrorText> error_;
  core::Seqlock<core::VelocityCommand> command_;
  bool finished_ = false;
  std::int64_t frames_ = 0;
  std::jthread acquire_;
  std::jthread recorder_;
  std::jthread drive_;
};

// Completes a recording whose recorder did not finish (crash, power loss). Throws
// camera::RecordingError saying why when DIR is complete already, has no partial header
// (not a teach recording of linenavd), or cannot be repaired.
struct RecoveryResult {
  std::int64_t frames = 0;        // rows kept, each with its frame
  std::int64_t torn_rows = 0;     // index rows dropped (cut short by the crash)
  std::int64_t stray_frames = 0;  // frame files without a row, removed
};
[[nodiscard]] RecoveryResult recoverRecording(const std::string& dir);

// The partial header's name.
inline constexpr const char* kPartialHeader = "recording.partial.yaml";

}  // namespace linenav::pipeline
