// SPDX-License-Identifier: MIT
// index.csv and poses.csv rows; see recording_tables.hpp.
#include "linenav/drivers/camera/recording_tables.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "linenav/core/durable_file.hpp"

namespace linenav::camera {

namespace {

constexpr const char* kFieldNames[] = {"frame", "capture_ns", "odom_x", "odom_y",   "odom_theta",  "v",
                                       "omega", "gt_x",       "gt_y",   "gt_theta", "frame_bytes", "frame_fnv1a64"};
std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  std::stringstream in(line);
  while (std::getline(in, field, ',')) out.push_back(field);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

}  // namespace

std::string formatIndexRow(const RecordingRow& row) {
  std::string s = std::to_string(row.frame) + ',' + std::to_string(row.capture_ns) + ',' + num(row.odometry.x) + ',' +
                  num(row.odometry.y) + ',' + num(row.odometry.theta) + ',' + num(row.v) + ',' + num(row.omega) + ',';
  if (row.ground_truth) {
    s += num(row.ground_truth->x) + ',' + num(row.ground_truth->y) + ',' + num(row.ground_truth->theta);
  } else {
    s += ",,";
  }
  s += ',' + std::to_string(row.frame_bytes) + ',' + core::hex64(row.frame_fnv1a64) + '\n';
  return s;
}

std::string formatPosesRow(std::int64_t frame, const cv::Matx44d& m) {
  std::string s = std::to_string(frame);
  char buf[32];
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) {
      std::snprintf(buf, sizeof buf, ",%.17g", m(r, c));
      s += buf;
    }
  }
  return s + '\n';
}

// index.csv -> rows; `v1` accepts the format-1 header and rows (no frame columns), for the
// upgrade.
std::vector<RecordingRow> parseIndex(const std::string& content, const std::string& file, bool v1_allowed) {
  std::vector<RecordingRow> rows;
  std::stringstream in(content);
  std::string line;
  if (!std::getline(in, line) || (line != kIndexHeader && !(v1_allowed && line == kIndexHeaderV1))) {
    throw RecordingError(file + ":1: expected the header '" + std::string(kIndexHeader) + "'");
  }
  const bool v1 = line == kIndexHeaderV1;
  const std::size_t fields = v1 ? 10 : 12;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    const std::string where = file + ":" + std::to_string(line_no);
    const std::vector<std::string> f = splitCsv(line);
    if (f.size() != fields) {
      throw RecordingError(where + ": expected " + std::to_string(fields) + " comma-separated fields, got " +
                           std::to_string(f.size()));
    }
    double v[10] = {};
    for (std::size_t i = 0; i < 10; ++i) {
      if (i >= 7 && f[i].empty()) continue;
      try {
        std::size_t used = 0;
        v[i] = std::stod(f[i], &used);
        if (used != f[i].size()) throw std::invalid_argument(f[i]);
      } catch (const std::exception&) {
        throw RecordingError(where + ": " + kFieldNames[i] + " = '" + f[i] + "': expected a number");
      }
    }
    RecordingRow row;
    try {
      row.frame = std::stoll(f[0]);
      row.capture_ns = std::stoll(f[1]);
    } catch (const std::exception&) {
      throw RecordingError(where + ": frame and capture_ns must be integers");
    }
    if (row.frame != static_cast<std::int64_t>(rows.size())) {
      throw RecordingError(where + ": frame = " + f[0] + ": expected " + std::to_string(rows.size()) +
                           " (frames are numbered consecutively from 0)");
    }
    if (!rows.empty() && row.capture_ns < rows.back().capture_ns) {
      throw RecordingError(where + ": capture_ns = " + f[1] + ": goes back in time");
    }
    row.odometry = {v[2], v[3], v[4]};
    row.v = v[5];
    row.omega = v[6];
    const bool gt = !f[7].empty() || !f[8].empty() || !f[9].empty();
    if (gt) {
      if (f[7].empty() || f[8].empty() || f[9].empty()) {
        throw RecordingError(where + ": ground truth needs all of gt_x, gt_y, gt_theta or none");
      }
      row.ground_truth = core::Pose2{v[7], v[8], v[9]};
    }
    if (!v1) {
      char* end = nullptr;
      errno = 0;
      const unsigned long long bytes = std::strtoull(f[10].c_str(), &end, 10);
      if (f[10].empty() || *end != '\0' || errno != 0 || bytes == 0 || f[10][0] == '-') {
        throw RecordingError(where + ": frame_bytes = '" + f[10] + "': expected the frame file's size in bytes");
      }
      row.frame_bytes = bytes;
      const std::string& h = f[11];
      bool hex = h.size() == 18 && h.compare(0, 2, "0x") == 0;
      for (std::size_t i = 2; hex && i < h.size(); ++i) hex = std::isxdigit(static_cast<unsigned char>(h[i])) != 0;
      if (!hex) throw RecordingError(where + ": frame_fnv1a64 = '" + h + "': expected 0x and 16 hex digits");
      row.frame_fnv1a64 = std::strtoull(h.c_str() + 2, nullptr, 16);
    }
    rows.push_back(row);
  }
  return rows;
}

// poses.csv -> one camera-to-world matrix per row of index.csv.
std::vector<cv::Matx44d> parsePoses(const std::string& content, const std::string& file, std::size_t frames) {
  std::stringstream in(content);
  std::string line;
  if (!std::getline(in, line) || line != kPosesHeader) {
    throw RecordingError(file + ":1: expected the header '" + std::string(kPosesHeader) + "'");
  }
  std::vector<cv::Matx44d> out;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    const std::string where = file + ":" + std::to_string(line_no);
    const std::vector<std::string> f = splitCsv(line);
    if (f.size() != 13) {
      throw RecordingError(where + ": expected 13 comma-separated fields (frame and 12 matrix entries), got " +
                           std::to_string(f.size()));
    }
    if (f[0] != std::to_string(out.size())) {
      throw RecordingError(where + ": frame = '" + f[0] + "': expected " + std::to_string(out.size()) +
                           " (one pose per frame of index.csv, in order)");
    }
    if (out.size() >= frames) {
      throw RecordingError(where + ": pose for frame " + f[0] + " but index.csv has " + std::to_string(frames) +
                           " frames");
    }
    cv::Matx44d m = cv::Matx44d::eye();
    for (int i = 0; i < 12; ++i) {
      const std::string& t = f[static_cast<std::size_t>(i) + 1];
      double v = 0.0;
      try {
        std::size_t used = 0;
        v = std::stod(t, &used);
        if (used != t.size() || !std::isfinite(v)) throw std::invalid_argument(t);
      } catch (const std::exception&) {
        throw RecordingError(where + ": field " + std::to_string(i + 2) + " = '" + t + "': expected a finite number");
      }
      m(i / 4, i % 4) = v;
    }
    out.push_back(m);
  }
  if (out.size() != frames) {
    throw RecordingError(file + ": has " + std::to_string(out.size()) + " poses but index.csv has " +
                         std::to_string(frames) + " frames");
  }
  return out;
}

}  // namespace linenav::camera
