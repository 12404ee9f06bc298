// SPDX-License-Identifier: MIT
// The two tables of a recording (recording.hpp): index.csv, one row per frame, and the
// optional poses.csv. Writing a row and parsing a table, with errors that name the file, the
// line and the field.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "linenav/drivers/camera/recording.hpp"

namespace linenav::camera {

inline constexpr const char* kIndexHeader =
    "frame,capture_ns,odom_x,odom_y,odom_theta,v,omega,gt_x,gt_y,gt_theta,frame_bytes,frame_fnv1a64";
// Format 1, before frames carried their size and hash (read by upgradeRecording only).
inline constexpr const char* kIndexHeaderV1 = "frame,capture_ns,odom_x,odom_y,odom_theta,v,omega,gt_x,gt_y,gt_theta";
inline constexpr const char* kPosesHeader = "frame,r00,r01,r02,t0,r10,r11,r12,t1,r20,r21,r22,t2";

// One line of index.csv (with its newline): numbers to 9 significant digits.
[[nodiscard]] std::string formatIndexRow(const RecordingRow& row);
// One line of poses.csv: the frame and the 3x4 top of the matrix to 17 significant digits.
[[nodiscard]] std::string formatPosesRow(std::int64_t frame, const cv::Matx44d& camera_to_world);

// index.csv's text -> rows, checked (header, field count, numbers, frames numbered 0, 1, ...,
// time never going back, ground truth all or none, frame size and hash). `v1_allowed`
// accepts the format-1 header and rows as well (no frame columns: size and hash left 0).
[[nodiscard]] std::vector<RecordingRow> parseIndex(const std::string& content, const std::string& file,
                                                   bool v1_allowed);
// poses.csv's text -> one camera-to-world matrix per frame of index.csv, in order.
[[nodiscard]] std::vector<cv::Matx44d> parsePoses(const std::string& content, const std::string& file,
                                                  std::size_t frames);

}  // namespace linenav::camera
