// SPDX-License-Identifier: MIT
// Importing an outside image sequence (a folder of PNG, JPEG or PGM files, e.g. from another
// robot or a public data set) as a recording in our format (recording.hpp), so that mapping,
// localization and replay run on it unchanged.
//
// - Order: file names sorted numerically ("f2" before "f10"; digit runs compare by value).
// - Pixels: stored as 8-bit grey, as every recording is (colour via BGR->grey luma, 16-bit
//   scaled to 8 bits). EXIF orientation is ignored: the calibration refers to the sensor.
//   A source that already is an 8-bit grey PNG of the recording's size is decoded (to check
//   it) and its bytes are stored unchanged; every other image is converted and encoded
//   losslessly as grey PNG by encodeGrayPng (image_import_png.hpp).
//   Decoding and encoding run on `threads` worker threads, the writes in frame order on the
//   calling thread.
// - Intrinsics: camera::readCalibration (calibration.hpp); the images' size fills in a size
//   the file does not state, and a stated size must equal it. Distortion is kept: the
//   extractor undistorts.
// - Time: frame i is captured at i / rate_hz.
// - Poses (optional): one text file per frame holding a 4x4 camera-to-world matrix (16
//   numbers, bottom row 0 0 0 1), matched to the image with the same frame number (the last
//   run of digits in the file name). Stored in full in poses.csv and, projected on the
//   ground plane (planarPose), as the ground-truth columns of index.csv.
// - Atomic and durable: frames are written into a temporary directory beside the target
//   (.NAME.importing-PID), which is renamed into place only after everything in it is on
//   disk (one syncfs per batch of frames and the final ones: Durability::batch) and
//   recording.yaml was written; an interrupted import leaves no recording at the target
//   path, and its temporary directory is removed by the next import to the same target. An
//   existing target is never touched.
// Every problem is an ImportError naming the file (and line or field) at fault.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <opencv2/core.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "linenav/core/types.hpp"
#include "linenav/drivers/camera/calibration.hpp"

namespace linenav::camera {

class ImportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ImportOptions {
  std::filesystem::path images;      // folder of images
  std::filesystem::path intrinsics;  // calibration file
  std::filesystem::path out;         // recording directory to create (must not exist)
  double rate_hz = 10.0;             // frame rate the images were taken at
  std::filesystem::path poses;       // folder of 4x4 pose files; empty: none
  int threads = 0;                   // decode/encode threads; 0: one per core
  int batch_frames = 256;            // frames per syncfs
  // Called after each frame is written (frames done, frames in all); may be empty.
  std::function<void(std::size_t done, std::size_t total)> progress;
};

struct ImportResult {
  std::int64_t frames = 0;
  core::Intrinsics intrinsics;
  CalibrationFile calibration;  // what the calibration file held (describeDistortion())
  std::int64_t copied = 0;      // frames whose PNG bytes were stored unchanged
  std::int64_t encoded = 0;     // frames converted and encoded
  int syncs = 0;                // syncfs calls (one per batch and the final one)
  int threads = 0;              // worker threads used
  bool poses = false;
  std::vector<std::filesystem::path> images;  // in recording order: frame i came from images[i]
};

[[nodiscard]] ImportResult importImages(const ImportOptions& options);

// Natural order of file names: runs of digits compare by their value (then by length, so
// "01" < "1" is decided), everything else byte by byte.
[[nodiscard]] bool naturalLess(const std::string& a, const std::string& b) noexcept;
// The frame number of a file: the last run of digits in its name without the extension.
[[nodiscard]] std::optional<std::int64_t> frameNumber(const std::filesystem::path& file);
// The image files (.png, .jpg, .jpeg, .pgm, any case) directly in `dir`, in natural order.
[[nodiscard]] std::vector<std::filesystem::path> listImages(const std::filesystem::path& dir);
// A 4x4 matrix as 16 whitespace-separated numbers (4 per line); the bottom row must be
// 0 0 0 1 and the rotation orthonormal (1e-3).
[[nodiscard]] cv::Matx44d readPoseMatrix(const std::filesystem::path& file);

// The ground-plane poses of camera-to-world matrices (OpenCV camera: x right, y down, z
// forward): the vertical world axis is the one the cameras' y axes point along on average,
// the plane axes complete a right-handed frame with "up", and theta is the heading of the
// camera's optical axis in that plane.
[[nodiscard]] std::vector<core::Pose2> planarPoses(const std::vector<cv::Matx44d>& camera_to_world);

}  // namespace linenav::camera
