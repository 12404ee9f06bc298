// Recordings on disk (DESIGN.md, "Data on disk"): a directory holding
//   frames/NNNNNN.png   lossless frames, numbered from 000000
//   index.csv           frame,capture_ns,odom_x,odom_y,odom_theta,v,omega,gt_x,gt_y,gt_theta
//                       (ground-truth columns empty for real recordings)
//   poses.csv           optional, written before recording.yaml: frame, then the 3x4 top of
//                       each frame's 4x4 camera-to-world matrix row by row (r00 r01 r02 t0
//                       r10 .. t2), for imported sequences that come with reference poses.
//                       Readers that predate it ignore the file; the format number stays 1.
//   recording.yaml      written last: format, intrinsics, resolution, source, world, seed,
//                       frame count, date
//
// Guarantees: RecordingWriter writes recording.yaml only in finish(), through a temporary
// file renamed into place, so a crashed or interrupted recording has none and
// RecordingReader refuses it as incomplete. RecordingReader validates everything when it
// opens: a missing recording.yaml, a malformed index row (file:line and field), a row count
// that disagrees with recording.yaml or a missing frame file is a RecordingError that says so;
// so is a poses.csv whose rows do not match index.csv one for one.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "linenav/core/types.hpp"

namespace linenav::camera {

class RecordingError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RecordingMeta {
  int format = 1;
  core::Intrinsics intrinsics;
  std::string source;  // camera address it was recorded from, e.g. sim:corridor
  std::string world;   // simulated world name, empty for real cameras
  std::uint64_t seed = 0;
  std::int64_t frames = 0;
  double rate_hz = 0.0;
  std::string date;     // ISO 8601 UTC, filled by finish() when empty
  std::string perturb;  // perturbation list of a simulated recording
  // Camera mount on the robot (m, m, rad).
  double camera_height = 0.0;
  double camera_delta = 0.0;
  double camera_tilt = 0.0;
};

struct RecordingRow {
  std::int64_t frame = 0;
  std::int64_t capture_ns = 0;
  core::Pose2 odometry;
  double v = 0.0;
  double omega = 0.0;
  std::optional<core::Pose2> ground_truth;
  // Full reference pose (camera to world, OpenCV camera axes), when the source had one;
  // written to poses.csv. Either every row of a recording has one or none has.
  std::optional<cv::Matx44d> camera_to_world;
};

[[nodiscard]] std::string framePath(const std::string& dir, std::int64_t frame);

class RecordingWriter {
 public:
  // Creates DIR (and DIR/frames); refuses a directory that already holds a recording.
  // Durable: each frame is written to a temporary file, fsynced and renamed into place
  // before its index row is appended and fsynced, so after a crash every row in index.csv
  // has its frame on disk and at most the last row is torn (see the teach recorder).
  explicit RecordingWriter(std::string dir, bool durable = false);
  ~RecordingWriter();
  RecordingWriter(const RecordingWriter&) = delete;
  RecordingWriter& operator=(const RecordingWriter&) = delete;

  // Appends one frame; row.frame is assigned here (0, 1, 2, ...).
  void write(const cv::Mat& image, RecordingRow row);
  // Writes recording.yaml (frames = number written). Nothing can be written after.
  void finish(RecordingMeta meta);

  [[nodiscard]] std::int64_t frames() const noexcept { return next_; }
  [[nodiscard]] const std::string& dir() const noexcept { return dir_; }

 private:
  std::string dir_;
  std::ofstream index_;
  std::ofstream poses_;  // opened with the first row that has camera_to_world
  std::int64_t next_ = 0;
  bool finished_ = false;
  bool durable_ = false;
  int index_fd_ = -1;   // durable: fsync handle on index.csv
  int frames_fd_ = -1;  // durable: fsync handle on frames/
};

// Writes DIR/recording.yaml for `meta` (date filled when empty) through a temporary file
// that is fsynced and renamed into place: what finish() does, also used to complete a
// recovered recording.
void writeRecordingYaml(const std::string& dir, RecordingMeta meta);

class RecordingReader {
 public:
  explicit RecordingReader(std::string dir);

  [[nodiscard]] const RecordingMeta& meta() const noexcept { return meta_; }
  [[nodiscard]] const std::vector<RecordingRow>& rows() const noexcept { return rows_; }
  [[nodiscard]] std::size_t size() const noexcept { return rows_.size(); }
  // Loads frame i into `out` (in place when it already has the size and type).
  void frame(std::size_t i, cv::Mat& out) const;
  [[nodiscard]] const std::string& dir() const noexcept { return dir_; }

 private:
  void readPoses();

  std::string dir_;
  RecordingMeta meta_;
  std::vector<RecordingRow> rows_;
};

}  // namespace linenav::camera
