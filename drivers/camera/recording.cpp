// SPDX-License-Identifier: MIT
// Recording writer and reader; see recording.hpp for the format.
#include "linenav/drivers/camera/recording.hpp"

#include <fcntl.h>
#include <opencv2/imgcodecs.hpp>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <map>
#include <sstream>

#include "linenav/core/clock.hpp"
#include "linenav/core/durable_file.hpp"
#include "linenav/core/intrinsics_yaml.hpp"
#include "linenav/core/yaml_reader.hpp"
#include "linenav/drivers/camera/recording_tables.hpp"

namespace linenav::camera {

namespace {

namespace fs = std::filesystem;

constexpr std::uint64_t kMaxYamlBytes = 16ULL << 20;
constexpr std::uint64_t kMaxTableBytes = 4ULL << 30;
constexpr unsigned char kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

// The frame's file name relative to the recording directory.
std::string frameName(std::int64_t frame) {
  char name[32];
  std::snprintf(name, sizeof name, "frames/%06lld.png", static_cast<long long>(frame));
  return name;
}

void syncFd(int fd, const std::string& what) {
  if (fd >= 0 && ::fsync(fd) != 0) throw RecordingError(what + ": fsync failed: " + std::strerror(errno));
}

void syncPath(const std::string& path, bool directory = false) {
  core::syncPathOrThrow<RecordingError>(path, directory);
}

std::string text(const std::vector<std::uint8_t>& bytes) {
  return std::string(bytes.begin(), bytes.end());
}

// The fields every format shares (all but the frame count and the manifest).
void readMetaFields(core::YamlReader& r, RecordingMeta& m) {
  r.get("source", m.source);
  r.get("world", m.world);
  r.get("seed", m.seed);
  r.get("rate_hz", m.rate_hz, core::atLeast(0.0));
  r.get("date", m.date);
  r.get("perturb", m.perturb);
  // The image size stands apart, in resolution (format 1 and 2).
  core::YamlReader res = r.section("resolution");
  core::readImageSize(res, m.intrinsics);
  res.finish();
  m.intrinsics = core::readIntrinsics(r.section("intrinsics"), core::ImageSize::apart, m.intrinsics);
  core::YamlReader cam = r.section("camera");
  cam.get("height", m.camera_height);
  cam.get("delta", m.camera_delta);
  cam.get("tilt", m.camera_tilt);
  cam.finish();
}

// A file of the recording, read with the checks of core::readRegularFile and compared with
// its manifest entry.
struct ManifestEntry {
  std::uint64_t bytes = 0;
  std::string fnv1a64;
  std::string field;
};

std::vector<std::uint8_t> readListed(const std::string& dir, const std::string& name, const ManifestEntry& e,
                                     const std::string& yaml) {
  core::CheckedFile f = core::readRegularFile(dir, name, e.bytes);
  if (!f.error.empty()) throw RecordingError(f.error + " (recording.yaml " + e.field + ")");
  const std::string actual = core::hex64(core::fnv1a64(f.bytes));
  if (actual != e.fnv1a64) {
    throw RecordingError((fs::path(dir) / name).string() + ": checksum mismatch: its FNV-1a 64 is " + actual + " but " +
                         yaml + " " + e.field + ".fnv1a64 says " + e.fnv1a64 + ": the file is corrupted or was edited");
  }
  return std::move(f.bytes);
}

}  // namespace

std::string framePath(const std::string& dir, std::int64_t frame) {
  return (fs::path(dir) / frameName(frame)).string();
}

std::vector<std::uint8_t> encodeFrame(const cv::Mat& gray) {
  if (gray.type() != CV_8UC1) throw RecordingError("frame: expected an 8-bit grey image");
  std::vector<std::uint8_t> png;
  // zlib's run-length strategy: on camera and rendered frames it encodes about twice as fast
  // as the default strategy at level 3 and the files come out 15-25 % smaller (measured on
  // the corridor renders and the mononav hallway frames); the level does not matter for it.
  if (!cv::imencode(".png", gray, png, {cv::IMWRITE_PNG_STRATEGY, cv::IMWRITE_PNG_STRATEGY_RLE})) {
    throw RecordingError("frame: PNG encoding failed");
  }
  return png;
}

RecordingWriter::~RecordingWriter() {
  if (index_fd_ >= 0) ::close(index_fd_);
  if (frames_fd_ >= 0) ::close(frames_fd_);
}

RecordingWriter::RecordingWriter(std::string dir, bool durable)
    : RecordingWriter(std::move(dir), durable ? Durability::per_frame : Durability::none) {}

RecordingWriter::RecordingWriter(std::string dir, Durability durability, int batch_frames)
    : dir_(std::move(dir)), durability_(durability), batch_frames_(std::max(1, batch_frames)) {
  if (fs::exists(fs::path(dir_) / "recording.yaml") || fs::exists(fs::path(dir_) / "index.csv")) {
    throw RecordingError(dir_ + ": already holds a recording; choose another directory");
  }
  std::error_code ec;
  fs::create_directories(fs::path(dir_) / "frames", ec);
  if (ec) throw RecordingError(dir_ + ": cannot create the recording directory: " + ec.message());
  index_.open(fs::path(dir_) / "index.csv");
  if (!index_) throw RecordingError(dir_ + "/index.csv: cannot create");
  index_ << kIndexHeader << '\n';
  if (durability_ != Durability::none) {
    index_.flush();
    index_fd_ = ::open((fs::path(dir_) / "index.csv").c_str(), O_RDONLY | O_CLOEXEC);
    frames_fd_ = ::open((fs::path(dir_) / "frames").c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (index_fd_ < 0 || frames_fd_ < 0) throw RecordingError(dir_ + ": cannot open for fsync");
  }
  if (durability_ == Durability::per_frame) {
    syncFd(index_fd_, dir_ + "/index.csv");
    syncPath(dir_, true);
  }
}

void RecordingWriter::write(const cv::Mat& image, RecordingRow row) {
  if (image.type() != CV_8UC1) {
    throw RecordingError(dir_ + ": frame " + std::to_string(next_) + ": expected an 8-bit grey image");
  }
  const std::vector<std::uint8_t> png = encodeFrame(image);
  writeEncoded(png, row);
}

void RecordingWriter::writeEncoded(std::span<const std::uint8_t> png, RecordingRow row,
                                   std::optional<std::uint64_t> fnv1a64) {
  if (finished_) throw RecordingError(dir_ + ": recording already finished");
  row.frame = next_;
  if (next_ > 0 && row.camera_to_world.has_value() != poses_.is_open()) {
    throw RecordingError(dir_ + ": frame " + std::to_string(next_) +
                         (row.camera_to_world ? " has a camera_to_world pose but the frames before it have none"
                                              : " has no camera_to_world pose but the frames before it have one"));
  }
  if (png.size() < sizeof kPngSignature || std::memcmp(png.data(), kPngSignature, sizeof kPngSignature) != 0) {
    throw RecordingError(dir_ + ": frame " + std::to_string(next_) + ": not PNG data");
  }
  row.frame_bytes = png.size();
  row.frame_fnv1a64 = fnv1a64 ? *fnv1a64 : core::fnv1a64(png);
  const std::string path = framePath(dir_, row.frame);
  if (durability_ == Durability::per_frame) {
    // The frame is whole on disk under its final name before its row exists.
    const std::string tmp = path + ".tmp.png";
    if (const std::string why = core::writeWholeFile(tmp, png, core::WriteSync::fsync); !why.empty()) {
      throw RecordingError(tmp + ": " + why);
    }
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) throw RecordingError(path + ": cannot rename into place: " + ec.message());
    syncFd(frames_fd_, dir_ + "/frames");
  } else if (const std::string why = core::writeWholeFile(
                 path, png, durability_ == Durability::batch ? core::WriteSync::writeback : core::WriteSync::none);
             !why.empty()) {
    throw RecordingError(path + ": " + why);
  }
  index_ << formatIndexRow(row);
  if (durability_ == Durability::per_frame) {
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
    poses_ << formatPosesRow(row.frame, *row.camera_to_world);
    if (!poses_) throw RecordingError(dir_ + "/poses.csv: write failed");
  }
  ++next_;
  if (durability_ == Durability::batch && ++unsynced_ >= batch_frames_) syncBatch();
}

void RecordingWriter::syncBatch() {
  index_.flush();
  if (poses_.is_open()) poses_.flush();
  if (!index_ || (poses_.is_open() && !poses_)) throw RecordingError(dir_ + ": index or poses write failed");
  // One call for the batch: the frames, their directory entries and the tables so far.
  if (::syncfs(frames_fd_) != 0) throw RecordingError(dir_ + ": syncfs failed: " + std::strerror(errno));
  ++batch_syncs_;
  unsynced_ = 0;
}

void RecordingWriter::finish(RecordingMeta meta) {
  if (finished_) throw RecordingError(dir_ + ": recording already finished");
  index_.flush();
  index_.close();
  if (!index_) throw RecordingError(dir_ + "/index.csv: write failed");
  if (poses_.is_open()) {
    poses_.flush();
    poses_.close();
    if (!poses_) throw RecordingError(dir_ + "/poses.csv: write failed");
  }
  if (durability_ == Durability::batch) {
    syncBatch();
  } else if (durability_ == Durability::per_frame) {
    syncFd(index_fd_, dir_ + "/index.csv");
    if (fs::exists(fs::path(dir_) / "poses.csv")) syncPath(dir_ + "/poses.csv");
  }
  meta.frames = next_;
  meta.format = kRecordingFormat;
  writeRecordingYaml(dir_, std::move(meta));
  finished_ = true;
}

void writeRecordingYaml(const std::string& dir, RecordingMeta meta) {
  if (meta.date.empty()) meta.date = core::utcIsoNow();
  struct Listed {
    std::string file;
    std::size_t bytes;
    std::uint64_t fnv1a64;
  };
  std::vector<Listed> files;
  for (const char* name : {"index.csv", "poses.csv"}) {
    const fs::path p = fs::path(dir) / name;
    std::error_code ec;
    if (std::string(name) == "poses.csv" && !fs::exists(fs::symlink_status(p, ec))) continue;
    const core::CheckedFile f = core::readSmallFile(p, kMaxTableBytes);
    if (!f.error.empty()) throw RecordingError(f.error);
    files.push_back({name, f.bytes.size(), core::fnv1a64(f.bytes)});
  }
  YAML::Emitter y;
  y << YAML::BeginMap;
  y << YAML::Key << "format" << YAML::Value << kRecordingFormat;
  y << YAML::Key << "source" << YAML::Value << meta.source;
  y << YAML::Key << "world" << YAML::Value << meta.world;
  y << YAML::Key << "seed" << YAML::Value << meta.seed;
  y << YAML::Key << "rate_hz" << YAML::Value << meta.rate_hz;
  y << YAML::Key << "date" << YAML::Value << meta.date;
  y << YAML::Key << "perturb" << YAML::Value << meta.perturb;
  y << YAML::Key << "resolution" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "width"
    << YAML::Value << meta.intrinsics.width << YAML::Key << "height" << YAML::Value << meta.intrinsics.height
    << YAML::EndMap;
  y << YAML::Key << "intrinsics" << YAML::Value;
  core::writeIntrinsics(y, meta.intrinsics, core::ImageSize::apart);
  y << YAML::Key << "camera" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "height" << YAML::Value
    << meta.camera_height << YAML::Key << "delta" << YAML::Value << meta.camera_delta << YAML::Key << "tilt"
    << YAML::Value << meta.camera_tilt << YAML::EndMap;
  y << YAML::Key << "manifest" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "frames" << YAML::Value << meta.frames;
  y << YAML::Key << "files" << YAML::Value << YAML::BeginSeq;
  for (const Listed& f : files) {
    y << YAML::Flow << YAML::BeginMap << YAML::Key << "file" << YAML::Value << f.file << YAML::Key << "bytes"
      << YAML::Value << f.bytes << YAML::Key << "fnv1a64" << YAML::Value << core::hex64(f.fnv1a64) << YAML::EndMap;
  }
  y << YAML::EndSeq << YAML::EndMap;
  y << YAML::EndMap;
  core::replaceFileDurably<RecordingError>(
      fs::path(dir) / "recording.yaml",
      core::sealYaml(std::string("# linenav recording metadata, written when the recording finished\n") + y.c_str() +
                     '\n'));
}

RecordingReader::RecordingReader(std::string dir) : dir_(std::move(dir)) {
  if (!fs::is_directory(dir_)) throw RecordingError(dir_ + ": no such recording directory");
  const fs::path yaml = fs::path(dir_) / "recording.yaml";
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(yaml, ec))) {
    throw RecordingError(dir_ + ": incomplete recording: recording.yaml is missing (the recorder did not finish)");
  }
  const core::CheckedFile file = core::readSmallFile(yaml, kMaxYamlBytes);
  if (!file.error.empty()) throw RecordingError(file.error);
  const std::string content = text(file.bytes);
  const core::SealCheck seal = core::checkSeal(content);
  if (!seal.ok) {
    int format = 0;
    if (!core::hasSealLine(content)) {
      try {
        format = YAML::Load(content)["format"].as<int>(0);
      } catch (const YAML::Exception&) {
        format = 0;
      }
    }
    if (format >= 1 && format < kRecordingFormat) {
      throw RecordingError(yaml.string() + ": format: recording format " + std::to_string(format) +
                           " has no checksums, so a damaged frame or index cannot be detected; check every frame "
                           "and add them with: linenav record upgrade " +
                           dir_);
    }
    throw RecordingError(yaml.string() + ": " + seal.field + ": " + seal.what);
  }

  std::map<std::string, ManifestEntry> listed;
  try {
    core::YamlReader r = core::YamlReader::fromString(content.substr(0, seal.body_bytes), yaml.string());
    r.require("format", meta_.format, core::inRange(kRecordingFormat, kRecordingFormat));
    readMetaFields(r, meta_);
    core::YamlReader manifest = r.section("manifest");
    manifest.require("frames", meta_.frames, core::atLeast<std::int64_t>(0));
    std::vector<core::YamlReader> files = manifest.sequence("files");
    for (std::size_t i = 0; i < files.size(); ++i) {
      std::string name;
      ManifestEntry e;
      e.field = "manifest.files[" + std::to_string(i) + "]";
      files[i].require("file", name, core::oneOf({"index.csv", "poses.csv"}));
      files[i].require("bytes", e.bytes);
      files[i].require("fnv1a64", e.fnv1a64, core::nonEmpty());
      files[i].finish();
      if (!listed.emplace(name, e).second) files[i].fail("file", name + " is listed twice");
    }
    manifest.finish();
    r.finish();
  } catch (const core::ConfigError& e) {
    throw RecordingError(e.what());
  }

  const std::string index = (fs::path(dir_) / "index.csv").string();
  const auto index_entry = listed.find("index.csv");
  if (index_entry == listed.end()) {
    throw RecordingError(yaml.string() + ": manifest.files does not list index.csv (every recording has an index)");
  }
  rows_ = parseIndex(text(readListed(dir_, "index.csv", index_entry->second, yaml.string())), index, false);
  if (static_cast<std::int64_t>(rows_.size()) != meta_.frames) {
    throw RecordingError(index + ": has " + std::to_string(rows_.size()) + " rows but " + yaml.string() +
                         " says manifest.frames = " + std::to_string(meta_.frames));
  }
  // Every frame is where its row says, a regular file of the recorded size: one lstat per
  // component, no reading (frame() checks the bytes).
  for (std::size_t i = 0; i < rows_.size(); ++i) {
    const core::CheckedFile f = core::readRegularFile(dir_, frameName(rows_[i].frame), rows_[i].frame_bytes, false);
    if (!f.error.empty()) {
      throw RecordingError(f.error + " (the frame of " + index + ":" + std::to_string(i + 2) + ")");
    }
  }
  const auto poses_entry = listed.find("poses.csv");
  if (poses_entry != listed.end()) {
    readPoses(text(readListed(dir_, "poses.csv", poses_entry->second, yaml.string())));
  } else if (fs::exists(fs::symlink_status(fs::path(dir_) / "poses.csv", ec))) {
    throw RecordingError(dir_ + "/poses.csv: present, but recording.yaml's manifest.files does not list it");
  }
}

void RecordingReader::readPoses(const std::string& content) {
  const std::vector<cv::Matx44d> poses = parsePoses(content, (fs::path(dir_) / "poses.csv").string(), rows_.size());
  for (std::size_t i = 0; i < poses.size(); ++i) rows_[i].camera_to_world = poses[i];
}

void RecordingReader::frame(std::size_t i, cv::Mat& out) const {
  if (i >= rows_.size()) throw RecordingError(dir_ + ": no frame " + std::to_string(i));
  const RecordingRow& row = rows_[i];
  const std::string path = framePath(dir_, row.frame);
  const core::CheckedFile f = core::readRegularFile(dir_, frameName(row.frame), row.frame_bytes);
  if (!f.error.empty()) throw RecordingError(f.error);
  if (core::fnv1a64(f.bytes) != row.frame_fnv1a64) {
    throw RecordingError(path + ": checksum mismatch: its FNV-1a 64 is " + core::hex64(core::fnv1a64(f.bytes)) +
                         " but index.csv row " + std::to_string(row.frame) + " says " + core::hex64(row.frame_fnv1a64) +
                         ": the frame is corrupted");
  }
  const cv::Mat img = cv::imdecode(f.bytes, cv::IMREAD_UNCHANGED);
  if (img.empty()) throw RecordingError(path + ": not a decodable PNG");
  if (img.type() != CV_8UC1) throw RecordingError(path + ": not an 8-bit grey frame");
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

UpgradeResult upgradeRecording(const std::string& dir) {
  const fs::path yaml = fs::path(dir) / "recording.yaml";
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw RecordingError(dir + ": no such recording directory");
  if (!fs::exists(fs::symlink_status(yaml, ec))) {
    throw RecordingError(dir +
                         ": no recording.yaml: not a finished recording (a crashed teach run is completed by "
                         "`linenav record recover`)");
  }
  const core::CheckedFile file = core::readSmallFile(yaml, kMaxYamlBytes);
  if (!file.error.empty()) throw RecordingError(file.error);
  const std::string content = text(file.bytes);
  if (core::checkSeal(content).ok) {
    throw RecordingError(yaml.string() + ": already format " + std::to_string(kRecordingFormat) +
                         ", nothing to upgrade");
  }
  if (core::hasSealLine(content)) {
    throw RecordingError(yaml.string() + ": " + core::checkSeal(content).what +
                         ": a damaged recording is not upgraded");
  }
  UpgradeResult result;
  RecordingMeta meta;
  try {
    core::YamlReader r = core::YamlReader::fromString(content, yaml.string());
    r.require("format", result.from_format, core::inRange(1, kRecordingFormat - 1));
    readMetaFields(r, meta);
    r.require("frames", meta.frames, core::atLeast<std::int64_t>(0));
    r.finish();
  } catch (const core::ConfigError& e) {
    throw RecordingError(e.what());
  }
  const fs::path index = fs::path(dir) / "index.csv";
  const core::CheckedFile index_file = core::readSmallFile(index, kMaxTableBytes);
  if (!index_file.error.empty()) throw RecordingError(index_file.error);
  // A v2 index is an upgrade that stopped after rewriting it; its frame columns are
  // recomputed from the files anyway.
  std::vector<RecordingRow> rows = parseIndex(text(index_file.bytes), index.string(), true);
  if (static_cast<std::int64_t>(rows.size()) != meta.frames) {
    throw RecordingError(index.string() + ": has " + std::to_string(rows.size()) + " rows but " + yaml.string() +
                         " says frames = " + std::to_string(meta.frames));
  }
  for (RecordingRow& row : rows) {
    const std::string path = framePath(dir, row.frame);
    const core::CheckedFile f = core::readSmallFile(path, kMaxTableBytes);
    if (!f.error.empty()) throw RecordingError(f.error);
    const cv::Mat img = cv::imdecode(f.bytes, cv::IMREAD_UNCHANGED);
    if (img.empty()) throw RecordingError(path + ": not a decodable PNG");
    if (img.type() != CV_8UC1 || img.cols != meta.intrinsics.width || img.rows != meta.intrinsics.height) {
      throw RecordingError(path + ": expected an 8-bit grey " + std::to_string(meta.intrinsics.width) + "x" +
                           std::to_string(meta.intrinsics.height) + " frame");
    }
    row.frame_bytes = f.bytes.size();
    row.frame_fnv1a64 = core::fnv1a64(f.bytes);
  }
  const fs::path poses = fs::path(dir) / "poses.csv";
  if (fs::exists(fs::symlink_status(poses, ec))) {
    const core::CheckedFile p = core::readSmallFile(poses, kMaxTableBytes);
    if (!p.error.empty()) throw RecordingError(p.error);
    (void)parsePoses(text(p.bytes), poses.string(), rows.size());
  }
  std::string table = std::string(kIndexHeader) + '\n';
  for (const RecordingRow& row : rows) table += formatIndexRow(row);
  core::replaceFileDurably<RecordingError>(index, table);
  writeRecordingYaml(dir, meta);
  result.frames = static_cast<std::int64_t>(rows.size());
  const RecordingReader check(dir);  // throws if the result is not a valid recording
  (void)check;
  return result;
}

}  // namespace linenav::camera
