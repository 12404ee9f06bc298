// SPDX-License-Identifier: MIT
// Recordings on disk (DESIGN.md, "Data on disk"), format 2: a directory holding
//   frames/NNNNNN.png   lossless 8-bit grey frames, numbered from 000000
//   index.csv           frame,capture_ns,odom_x,odom_y,odom_theta,v,omega,gt_x,gt_y,gt_theta,
//                       frame_bytes,frame_fnv1a64 (ground-truth columns empty for real
//                       recordings; the last two: size and FNV-1a 64 of the frame's file)
//   poses.csv           optional, written before recording.yaml: frame, then the 3x4 top of
//                       each frame's 4x4 camera-to-world matrix row by row (r00 r01 r02 t0
//                       r10 .. t2), for imported sequences that come with reference poses.
//   recording.yaml      written last: format, intrinsics, resolution, source, world, seed,
//                       date, and manifest: {frames, files: [{file, bytes, fnv1a64}]} for
//                       index.csv and poses.csv; sealed (core/durable_file.hpp)
//
// Guarantees: RecordingWriter writes recording.yaml only in finish(), through a temporary
// file renamed into place, so a crashed or interrupted recording has none and
// RecordingReader refuses it as incomplete. Nothing is misread: RecordingReader refuses a
// recording.yaml whose seal does not hold (a changed byte, a truncation: naming the section),
// an index.csv or poses.csv whose size or checksum differs from the manifest, a malformed
// index row (file:line and field), a row count that disagrees with the manifest, and a frame
// that is missing, not a regular file (lstat: no symbolic link, no device) or not of the size
// its row records, all when it opens; frame() reads exactly the recorded size and refuses a
// checksum mismatch before decoding. Recordings of format 1 (no checksums) are refused with
// the command that checks and upgrades them in place (upgradeRecording, `linenav record
// upgrade DIR`): a recording is a teach run that cannot be redone, so it is kept, not rebuilt.
#pragma once

#include <cstdint>
#include <fstream>
#include <opencv2/core.hpp>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "linenav/core/types.hpp"

namespace linenav::camera {

class RecordingError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr int kRecordingFormat = 2;

struct RecordingMeta {
  int format = kRecordingFormat;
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
  // Size and FNV-1a 64 of the frame's PNG file: set by the writer and by the reader.
  std::uint64_t frame_bytes = 0;
  std::uint64_t frame_fnv1a64 = 0;
};

[[nodiscard]] std::string framePath(const std::string& dir, std::int64_t frame);

// How a writer makes its frames survive a crash or a power cut.
enum class Durability {
  none,       // simulated and test recordings: no fsync
  per_frame,  // the teach recorder: each frame is written to a temporary file, fsynced and
              // renamed into place before its index row is appended and fsynced, so after
              // a crash every row in index.csv has its frame on disk and at most the last
              // row is torn (see the teach recorder)
  batch,      // a recording written into a private directory that is renamed into place
              // only after finish() (import): frames go straight to their names, and one
              // syncfs() per batch of frames plus the final ones in finish() make all of it
              // durable before recording.yaml exists
};

// The PNG bytes a recording stores for an 8-bit grey frame (what write() encodes).
[[nodiscard]] std::vector<std::uint8_t> encodeFrame(const cv::Mat& gray);

class RecordingWriter {
 public:
  // Creates DIR (and DIR/frames); refuses a directory that already holds a recording.
  explicit RecordingWriter(std::string dir, bool durable = false);
  RecordingWriter(std::string dir, Durability durability, int batch_frames = 256);
  ~RecordingWriter();
  RecordingWriter(const RecordingWriter&) = delete;
  RecordingWriter& operator=(const RecordingWriter&) = delete;

  // Appends one 8-bit grey frame; row.frame is assigned here (0, 1, 2, ...).
  void write(const cv::Mat& image, RecordingRow row);
  // Appends a frame already encoded as an 8-bit grey PNG (encodeFrame(), or an outside PNG
  // checked to be one); `fnv1a64` is its hash when the caller computed it already.
  void writeEncoded(std::span<const std::uint8_t> png, RecordingRow row, std::optional<std::uint64_t> fnv1a64 = {});
  // Writes recording.yaml (frames = number written). Nothing can be written after.
  void finish(RecordingMeta meta);

  [[nodiscard]] std::int64_t frames() const noexcept { return next_; }
  [[nodiscard]] const std::string& dir() const noexcept { return dir_; }
  // syncfs() calls made so far in batch mode (one per batch, and finish()'s).
  [[nodiscard]] int batchSyncs() const noexcept { return batch_syncs_; }

 private:
  void syncBatch();

  std::string dir_;
  std::ofstream index_;
  std::ofstream poses_;  // opened with the first row that has camera_to_world
  std::int64_t next_ = 0;
  bool finished_ = false;
  Durability durability_ = Durability::none;
  int batch_frames_ = 256;
  int unsynced_ = 0;  // batch: frames written since the last syncfs
  int batch_syncs_ = 0;
  int index_fd_ = -1;   // durable: fsync handle on index.csv
  int frames_fd_ = -1;  // durable: fsync handle on frames/ (and syncfs handle in batch mode)
};

// Writes DIR/recording.yaml for `meta` (date filled when empty; format and frames as
// given), with the manifest of DIR/index.csv and DIR/poses.csv as they are on disk, sealed,
// through a temporary file that is fsynced and renamed into place: what finish() does, also
// used to complete a recovered recording.
void writeRecordingYaml(const std::string& dir, RecordingMeta meta);

// Brings a recording of format 1 to format 2 in place: checks every row and decodes every
// frame (8-bit grey of the recorded size, a regular file), then rewrites index.csv with the
// frames' sizes and checksums and recording.yaml with its manifest and seal (each through a
// temporary file and a rename). A crash half-way leaves a recording that is refused until
// the upgrade is run again. Throws RecordingError naming the file at fault.
struct UpgradeResult {
  std::int64_t frames = 0;
  int from_format = 0;
};
[[nodiscard]] UpgradeResult upgradeRecording(const std::string& dir);

class RecordingReader {
 public:
  explicit RecordingReader(std::string dir);

  [[nodiscard]] const RecordingMeta& meta() const noexcept { return meta_; }
  [[nodiscard]] const std::vector<RecordingRow>& rows() const noexcept { return rows_; }
  [[nodiscard]] std::size_t size() const noexcept { return rows_.size(); }
  // Loads frame i into `out` (in place when it already has the size and type), after
  // checking its file's type, size and checksum against its row.
  void frame(std::size_t i, cv::Mat& out) const;
  [[nodiscard]] const std::string& dir() const noexcept { return dir_; }

 private:
  void readPoses(const std::string& text);

  std::string dir_;
  RecordingMeta meta_;
  std::vector<RecordingRow> rows_;
};

}  // namespace linenav::camera
