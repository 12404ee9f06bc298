// Recording writer and reader; see recording.hpp for the format.
#include "linenav/drivers/camera/recording.hpp"

#include <opencv2/imgcodecs.hpp>

#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <sstream>

#include "linenav/core/clock.hpp"
#include "linenav/core/durable_file.hpp"
#include "linenav/core/yaml_reader.hpp"

namespace linenav::camera {

namespace {

namespace fs = std::filesystem;

constexpr const char* kHeader = "frame,capture_ns,odom_x,odom_y,odom_theta,v,omega,gt_x,gt_y,gt_theta";
constexpr const char* kPosesHeader = "frame,r00,r01,r02,t0,r10,r11,r12,t1,r20,r21,r22,t2";
constexpr const char* kFieldNames[] = {"frame", "capture_ns", "odom_x", "odom_y", "odom_theta",
                                       "v",     "omega",      "gt_x",   "gt_y",   "gt_theta"};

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

std::string framePath(const std::string& dir, std::int64_t frame) {
  char name[32];
  std::snprintf(name, sizeof name, "%06lld.png", static_cast<long long>(frame));
  return (fs::path(dir) / "frames" / name).string();
}

namespace {

void syncFd(int fd, const std::string& what) {
  if (fd >= 0 && ::fsync(fd) != 0) throw RecordingError(what + ": fsync failed");
}

void syncPath(const std::string& path, bool directory = false) {
  core::syncPathOrThrow<RecordingError>(path, directory);
}

}  // namespace

RecordingWriter::~RecordingWriter() {
  if (index_fd_ >= 0) ::close(index_fd_);
  if (frames_fd_ >= 0) ::close(frames_fd_);
}

RecordingWriter::RecordingWriter(std::string dir, bool durable) : dir_(std::move(dir)), durable_(durable) {
  if (fs::exists(fs::path(dir_) / "recording.yaml") || fs::exists(fs::path(dir_) / "index.csv")) {
    throw RecordingError(dir_ + ": already holds a recording; choose another directory");
  }
  std::error_code ec;
  fs::create_directories(fs::path(dir_) / "frames", ec);
  if (ec) throw RecordingError(dir_ + ": cannot create the recording directory: " + ec.message());
  index_.open(fs::path(dir_) / "index.csv");
  if (!index_) throw RecordingError(dir_ + "/index.csv: cannot create");
  index_ << kHeader << '\n';
  if (durable_) {
    index_.flush();
    index_fd_ = ::open((fs::path(dir_) / "index.csv").c_str(), O_RDONLY | O_CLOEXEC);
    frames_fd_ = ::open((fs::path(dir_) / "frames").c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (index_fd_ < 0 || frames_fd_ < 0) throw RecordingError(dir_ + ": cannot open for fsync");
    syncFd(index_fd_, dir_ + "/index.csv");
    syncPath(dir_, true);
  }
}

void RecordingWriter::write(const cv::Mat& image, RecordingRow row) {
  if (finished_) throw RecordingError(dir_ + ": recording already finished");
  row.frame = next_;
  if (next_ > 0 && row.camera_to_world.has_value() != poses_.is_open()) {
    throw RecordingError(dir_ + ": frame " + std::to_string(next_) +
                         (row.camera_to_world ? " has a camera_to_world pose but the frames before it have none"
                                              : " has no camera_to_world pose but the frames before it have one"));
  }
  const std::string path = framePath(dir_, row.frame);
  if (durable_) {
    // The frame is whole on disk under its final name before its row exists.
    const std::string tmp = path + ".tmp.png";
    if (!cv::imwrite(tmp, image, {cv::IMWRITE_PNG_COMPRESSION, 3})) throw RecordingError(tmp + ": cannot write frame");
    syncPath(tmp);
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) throw RecordingError(path + ": cannot rename into place: " + ec.message());
    syncFd(frames_fd_, dir_ + "/frames");
  } else if (!cv::imwrite(path, image, {cv::IMWRITE_PNG_COMPRESSION, 3})) {
    throw RecordingError(path + ": cannot write frame");
  }
  index_ << row.frame << ',' << row.capture_ns << ',' << num(row.odometry.x) << ',' << num(row.odometry.y) << ','
         << num(row.odometry.theta) << ',' << num(row.v) << ',' << num(row.omega) << ',';
  if (row.ground_truth) {
    index_ << num(row.ground_truth->x) << ',' << num(row.ground_truth->y) << ',' << num(row.ground_truth->theta);
  } else {
    index_ << ",,";
  }
  index_ << '\n';
  if (durable_) {
    index_.flush();
    syncFd(index_fd_, dir_ + "/index.csv");
  }
  if (!index_) throw RecordingError(dir_ + "/index.csv: write failed");
  if (row.camera_to_world) {
    if (!poses_.is_open()) {
      poses_.open(fs::path(dir_) / "poses.csv");
      if (!poses_) throw RecordingError(dir_ + "/poses.csv: cannot create");
      poses_ << kPosesHeader << '\n';
    }
    char buf[32];
    poses_ << row.frame;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 4; ++c) {
        std::snprintf(buf, sizeof buf, "%.17g", (*row.camera_to_world)(r, c));
        poses_ << ',' << buf;
      }
    }
    poses_ << '\n';
    if (!poses_) throw RecordingError(dir_ + "/poses.csv: write failed");
  }
  ++next_;
}

void RecordingWriter::finish(RecordingMeta meta) {
  if (finished_) throw RecordingError(dir_ + ": recording already finished");
  index_.flush();
  index_.close();
  if (!index_) throw RecordingError(dir_ + "/index.csv: write failed");
  if (durable_) syncFd(index_fd_, dir_ + "/index.csv");
  if (poses_.is_open()) {
    poses_.flush();
    poses_.close();
    if (!poses_) throw RecordingError(dir_ + "/poses.csv: write failed");
    if (durable_) syncPath(dir_ + "/poses.csv");
  }
  meta.frames = next_;
  writeRecordingYaml(dir_, std::move(meta));
  finished_ = true;
}

void writeRecordingYaml(const std::string& dir, RecordingMeta meta) {
  if (meta.date.empty()) meta.date = core::utcIsoNow();
  YAML::Emitter y;
  y << YAML::BeginMap;
  y << YAML::Key << "format" << YAML::Value << meta.format;
  y << YAML::Key << "source" << YAML::Value << meta.source;
  y << YAML::Key << "world" << YAML::Value << meta.world;
  y << YAML::Key << "seed" << YAML::Value << meta.seed;
  y << YAML::Key << "frames" << YAML::Value << meta.frames;
  y << YAML::Key << "rate_hz" << YAML::Value << meta.rate_hz;
  y << YAML::Key << "date" << YAML::Value << meta.date;
  y << YAML::Key << "perturb" << YAML::Value << meta.perturb;
  y << YAML::Key << "resolution" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "width"
    << YAML::Value << meta.intrinsics.width << YAML::Key << "height" << YAML::Value << meta.intrinsics.height
    << YAML::EndMap;
  y << YAML::Key << "intrinsics" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "fx" << YAML::Value << meta.intrinsics.fx << YAML::Key << "fy" << YAML::Value << meta.intrinsics.fy;
  y << YAML::Key << "cx" << YAML::Value << meta.intrinsics.cx << YAML::Key << "cy" << YAML::Value << meta.intrinsics.cy;
  y << YAML::Key << "distortion" << YAML::Value << YAML::Flow << YAML::BeginMap;
  const char* names[5] = {"k1", "k2", "p1", "p2", "k3"};
  for (std::size_t i = 0; i < 5; ++i) y << YAML::Key << names[i] << YAML::Value << meta.intrinsics.distortion[i];
  y << YAML::EndMap << YAML::EndMap;
  y << YAML::Key << "camera" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "height" << YAML::Value
    << meta.camera_height << YAML::Key << "delta" << YAML::Value << meta.camera_delta << YAML::Key << "tilt"
    << YAML::Value << meta.camera_tilt << YAML::EndMap;
  y << YAML::EndMap;
  core::replaceFileDurably<RecordingError>(
      fs::path(dir) / "recording.yaml",
      std::string("# linenav recording metadata, written when the recording finished\n") + y.c_str() + '\n');
}

RecordingReader::RecordingReader(std::string dir) : dir_(std::move(dir)) {
  if (!fs::is_directory(dir_)) throw RecordingError(dir_ + ": no such recording directory");
  const fs::path yaml = fs::path(dir_) / "recording.yaml";
  if (!fs::exists(yaml)) {
    throw RecordingError(dir_ + ": incomplete recording: recording.yaml is missing (the recorder did not finish)");
  }
  try {
    core::YamlReader r = core::YamlReader::fromFile(yaml.string());
    r.require("format", meta_.format, core::inRange(1, 1));
    r.get("source", meta_.source);
    r.get("world", meta_.world);
    r.get("seed", meta_.seed);
    r.require("frames", meta_.frames, core::atLeast<std::int64_t>(0));
    r.get("rate_hz", meta_.rate_hz, core::atLeast(0.0));
    r.get("date", meta_.date);
    r.get("perturb", meta_.perturb);
    core::YamlReader res = r.section("resolution");
    res.require("width", meta_.intrinsics.width, core::inRange(1, 16384));
    res.require("height", meta_.intrinsics.height, core::inRange(1, 16384));
    res.finish();
    core::YamlReader k = r.section("intrinsics");
    k.require("fx", meta_.intrinsics.fx, core::greaterThan(0.0));
    k.require("fy", meta_.intrinsics.fy, core::greaterThan(0.0));
    k.require("cx", meta_.intrinsics.cx);
    k.require("cy", meta_.intrinsics.cy);
    core::YamlReader d = k.section("distortion");
    const char* names[5] = {"k1", "k2", "p1", "p2", "k3"};
    for (std::size_t i = 0; i < 5; ++i) d.get(names[i], meta_.intrinsics.distortion[i]);
    d.finish();
    k.finish();
    core::YamlReader cam = r.section("camera");
    cam.get("height", meta_.camera_height);
    cam.get("delta", meta_.camera_delta);
    cam.get("tilt", meta_.camera_tilt);
    cam.finish();
    r.finish();
  } catch (const core::ConfigError& e) {
    throw RecordingError(e.what());
  }

  const fs::path index = fs::path(dir_) / "index.csv";
  std::ifstream in(index);
  if (!in) throw RecordingError(index.string() + ": missing (every recording has an index)");
  std::string line;
  int line_no = 0;
  if (!std::getline(in, line) || line != kHeader) {
    throw RecordingError(index.string() + ":1: expected the header '" + std::string(kHeader) + "'");
  }
  ++line_no;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    const std::string where = index.string() + ":" + std::to_string(line_no);
    const std::vector<std::string> f = splitCsv(line);
    if (f.size() != 10) {
      throw RecordingError(where + ": expected 10 comma-separated fields, got " + std::to_string(f.size()));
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
    if (row.frame != static_cast<std::int64_t>(rows_.size())) {
      throw RecordingError(where + ": frame = " + f[0] + ": expected " + std::to_string(rows_.size()) +
                           " (frames are numbered consecutively from 0)");
    }
    if (!rows_.empty() && row.capture_ns < rows_.back().capture_ns) {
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
    rows_.push_back(row);
    const std::string frame = framePath(dir_, row.frame);
    if (!fs::exists(frame)) {
      throw RecordingError(frame + ": missing frame (listed in " + where + ")");
    }
  }
  if (static_cast<std::int64_t>(rows_.size()) != meta_.frames) {
    throw RecordingError(index.string() + ": has " + std::to_string(rows_.size()) + " rows but " + yaml.string() +
                         " says frames = " + std::to_string(meta_.frames));
  }
  readPoses();
}

void RecordingReader::readPoses() {
  const fs::path file = fs::path(dir_) / "poses.csv";
  if (!fs::exists(file)) return;
  std::ifstream in(file);
  std::string line;
  if (!in || !std::getline(in, line) || line != kPosesHeader) {
    throw RecordingError(file.string() + ":1: expected the header '" + std::string(kPosesHeader) + "'");
  }
  int line_no = 1;
  std::size_t next = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    const std::string where = file.string() + ":" + std::to_string(line_no);
    const std::vector<std::string> f = splitCsv(line);
    if (f.size() != 13) {
      throw RecordingError(where + ": expected 13 comma-separated fields (frame and 12 matrix entries), got " +
                           std::to_string(f.size()));
    }
    if (f[0] != std::to_string(next)) {
      throw RecordingError(where + ": frame = '" + f[0] + "': expected " + std::to_string(next) +
                           " (one pose per frame of index.csv, in order)");
    }
    if (next >= rows_.size()) {
      throw RecordingError(where + ": pose for frame " + f[0] + " but index.csv has " + std::to_string(rows_.size()) +
                           " frames");
    }
    cv::Matx44d m = cv::Matx44d::eye();
    for (int i = 0; i < 12; ++i) {
      const std::string& text = f[static_cast<std::size_t>(i) + 1];
      double v = 0.0;
      try {
        std::size_t used = 0;
        v = std::stod(text, &used);
        if (used != text.size() || !std::isfinite(v)) throw std::invalid_argument(text);
      } catch (const std::exception&) {
        throw RecordingError(where + ": field " + std::to_string(i + 2) + " = '" + text +
                             "': expected a finite number");
      }
      m(i / 4, i % 4) = v;
    }
    rows_[next++].camera_to_world = m;
  }
  if (next != rows_.size()) {
    throw RecordingError(file.string() + ": has " + std::to_string(next) + " poses but index.csv has " +
                         std::to_string(rows_.size()) + " frames");
  }
}

void RecordingReader::frame(std::size_t i, cv::Mat& out) const {
  if (i >= rows_.size()) throw RecordingError(dir_ + ": no frame " + std::to_string(i));
  const std::string path = framePath(dir_, rows_[i].frame);
  const cv::Mat img = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (img.empty()) throw RecordingError(path + ": missing or unreadable frame");
  if (img.cols != meta_.intrinsics.width || img.rows != meta_.intrinsics.height) {
    throw RecordingError(path + ": is " + std::to_string(img.cols) + "x" + std::to_string(img.rows) +
                         " but recording.yaml says " + std::to_string(meta_.intrinsics.width) + "x" +
                         std::to_string(meta_.intrinsics.height));
  }
  if (out.size() == img.size() && out.type() == img.type()) {
    img.copyTo(out);
  } else {
    out = img;
  }
}

}  // namespace linenav::camera
