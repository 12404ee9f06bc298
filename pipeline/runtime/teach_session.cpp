// SPDX-License-Identifier: MIT
// Teach mode threads and recording recovery; see teach_session.hpp.
#include "linenav/pipeline/runtime/teach_session.hpp"

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "linenav/core/durable_file.hpp"
#include "linenav/core/intrinsics_yaml.hpp"
#include "linenav/core/thread.hpp"
#include "linenav/core/yaml_reader.hpp"

namespace linenav::pipeline {

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

constexpr auto kPoll = 1ms;  // the recorder's idle poll; it is not on the control path

core::ThreadOptions threadOptions(const char* name, const core::StageThreadConfig& c) {
  return core::ThreadOptions{name, c.cpu, c.priority};
}

// What recording.yaml will say, minus the frame count and the date it finished.
void writePartialHeader(const std::string& dir, const camera::RecordingMeta& m) {
  YAML::Emitter y;
  y << YAML::BeginMap;
  y << YAML::Key << "source" << YAML::Value << m.source;
  y << YAML::Key << "world" << YAML::Value << m.world;
  y << YAML::Key << "rate_hz" << YAML::Value << m.rate_hz;
  y << YAML::Key << "intrinsics" << YAML::Value;
  core::writeIntrinsics(y, m.intrinsics);
  y << YAML::Key << "camera_height" << YAML::Value << m.camera_height;
  y << YAML::Key << "camera_delta" << YAML::Value << m.camera_delta;
  y << YAML::Key << "camera_tilt" << YAML::Value << m.camera_tilt;
  y << YAML::EndMap;
  core::replaceFileDurably<camera::RecordingError>(
      fs::path(dir) / kPartialHeader,
      "# linenavd teach recording in progress; recording.yaml replaces this file when it finishes.\n"
      "# After a crash: linenav record recover " +
          dir + "\n" + y.c_str() + '\n');
}

camera::RecordingMeta readPartialHeader(const std::string& dir) {
  const fs::path file = fs::path(dir) / kPartialHeader;
  camera::RecordingMeta m;
  try {
    core::YamlReader r = core::YamlReader::fromFile(file.string());
    r.get("source", m.source);
    r.get("world", m.world);
    r.get("rate_hz", m.rate_hz, core::atLeast(0.0));
    m.intrinsics = core::readIntrinsics(r.section("intrinsics"));
    r.get("camera_height", m.camera_height);
    r.get("camera_delta", m.camera_delta);
    r.get("camera_tilt", m.camera_tilt);
    r.finish();
  } catch (const core::ConfigError& e) {
    throw camera::RecordingError(e.what());
  }
  return m;
}

}  // namespace

TeachSession::TeachSession(TeachSessionOptions options, camera::Camera& camera, pioneer::Robot& robot,
                           TeachDriver driver)
    : options_(std::move(options)),
      camera_(camera),
      robot_(robot),
      driver_(std::move(driver)),
      writer_(options_.dir, /*durable=*/true),
      pool_(static_cast<std::size_t>(options_.pool_slots),
            core::ImageFormat{camera.intrinsics().width, camera.intrinsics().height, 1}),
      ring_(static_cast<std::size_t>(options_.ring_capacity)) {
  options_.meta.rate_hz = options_.record_hz;
  options_.meta.intrinsics = camera.intrinsics();
  writePartialHeader(options_.dir, options_.meta);
}

TeachSession::~TeachSession() {
  try {
    (void)finish();
  } catch (const std::exception&) {
    // The destructor must not throw; the partial header stays for recovery.
  }
}

void TeachSession::start() {
  last_frame_ns_.store(core::toNs(core::now()), std::memory_order_release);
  recorder_ = core::startThread(threadOptions("ln-recorder", options_.recorder),
                                [this](std::stop_token s) { recorderLoop(s); });
  acquire_ = core::startThread(threadOptions("ln-teach-acq", options_.acquire),
                               [this](std::stop_token s) { acquireLoop(s); });
  drive_ = core::startThread(threadOptions("ln-drive", options_.drive), [this](std::stop_token s) { driveLoop(s); });
}

std::int64_t TeachSession::finish() {
  if (finished_) return frames_;
  for (std::jthread* t : {&drive_, &acquire_}) {
    t->request_stop();
    if (t->joinable()) t->join();
  }
  robot_.stop();
  recorder_.request_stop();
  if (recorder_.joinable()) recorder_.join();
  // Frames still queued when the recorder stopped are written here (the threads are gone,
  // so this thread is now the ring's only consumer and the pool's only releaser).
  while (writeOne()) {
  }
  finished_ = true;
  if (failed()) {
    frames_ = writer_.frames();
    throw camera::RecordingError(error());
  }
  writer_.finish(options_.meta);
  std::error_code ec;
  fs::remove(fs::path(options_.dir) / kPartialHeader, ec);
  frames_ = writer_.frames();
  return frames_;
}

std::string TeachSession::error() const { return error_.load().text.data(); }

std::uint64_t TeachSession::drops() const noexcept { return queue_drops_.load(std::memory_order_relaxed) + pool_.exhausted(); }

void TeachSession::acquireLoop(std::stop_token stop) {
  std::optional<core::FrameRef> held;
  const core::Duration period = core::fromSeconds(1.0 / options_.record_hz);
  core::Timestamp next_due{};
  while (!stop.stop_requested()) {
    if (!held) held = pool_.acquire();
    if (!held) {  // the recorder holds every slot: it is behind
      core::sleepUntil(core::now() + kPoll);
      continue;
    }
    const core::FrameRef ref = *held;
    cv::Mat image(ref->format.height, ref->format.width, CV_8UC1, ref->pixels);
    const camera::GrabResult got = camera_.grab(image, 100ms);
    if (!got.ok()) continue;  // the daemon's supervisor judges camera loss from lastFrame()
    last_frame_ns_.store(core::toNs(core::now()), std::memory_order_release);
    grabbed_.fetch_add(1, std::memory_order_relaxed);
    if (got.capture_time < next_due) continue;  // not due: grab into the same slot again
    next_due = std::max(next_due + period, got.capture_time + period / 2);
    const pioneer::RobotState r = robot_.state();
    TeachItem item;
    item.frame = ref;
    item.frame->capture_time = got.capture_time;
    item.frame->sequence = got.sequence;
    item.row.capture_ns = core::toNs(got.capture_time);
    item.row.odometry = r.pose;
    item.row.v = r.v;
    item.row.omega = r.omega;
    item.row.ground_truth = got.ground_truth;
    if (ring_.tryPush(item)) {
      held.reset();
    } else {
      queue_drops_.fetch_add(1, std::memory_order_relaxed);
    }
  }
  // A held slot is not released here: only the recorder may return slots.
}

bool TeachSession::writeOne() {
  std::optional<TeachItem> item = ring_.tryPop();
  if (!item) return false;
  if (!failed()) {
    try {
      const cv::Mat image(item->frame->format.height, item->frame->format.width, CV_8UC1, item->frame->pixels);
      writer_.write(image, item->row);
      written_.fetch_add(1, std::memory_order_relaxed);
    } catch (const std::exception& e) {
      ErrorText t;
      std::snprintf(t.text.data(), t.text.size(), "%s", e.what());
      error_.store(t);
      failed_.store(true, std::memory_order_release);
    }
  }
  (void)pool_.release(item->frame);
  return true;
}

void TeachSession::recorderLoop(std::stop_token stop) {
  while (!stop.stop_requested()) {
    if (!writeOne()) core::sleepUntil(core::now() + kPoll);
  }
}

void TeachSession::driveLoop(std::stop_token stop) {
  core::PeriodicTimer timer(core::fromSeconds(1.0 / options_.drive_hz));
  while (!stop.stop_requested()) {
    const core::Timestamp now = timer.wait();
    const std::optional<core::VelocityCommand> cmd = driver_ ? driver_(now) : std::nullopt;
    if (!cmd) {
      robot_.stop();
      command_.store({});
      driver_done_.store(true, std::memory_order_release);
      return;
    }
    // Robot::command entry point (teach). Safe: this thread runs only between start() and
    // finish(), which only the daemon's startTeach() (an operator's `teach`) and its stops
    // call; the gamepad driver returns zero unless the dead-man button is held and its
    // reports are fresh (usb::Teleop); after an e-stop the driver refuses every command
    // until an operator starts motion again.
    robot_.command(*cmd);
    command_.store(*cmd);
  }
}

RecoveryResult recoverRecording(const std::string& dir) {
  const fs::path root(dir);
  if (!fs::is_directory(root)) throw camera::RecordingError(dir + ": no such recording directory");
  if (fs::exists(root / "recording.yaml")) {
    throw camera::RecordingError(dir + ": recording.yaml exists: the recording is complete, nothing to recover");
  }
  if (!fs::exists(root / kPartialHeader)) {
    throw camera::RecordingError(dir + ": no " + std::string(kPartialHeader) +
                                 ": not a recording started by linenavd's teach mode, cannot recover it");
  }
  camera::RecordingMeta meta = readPartialHeader(dir);
  const fs::path index = root / "index.csv";
  std::string text;
  {
    std::ifstream in(index, std::ios::binary);
    if (!in) throw camera::RecordingError(index.string() + ": missing: nothing was recorded");
    std::stringstream s;
    s << in.rdbuf();
    text = s.str();
  }
  // Keep the header and every whole row whose frame number is the next one and whose
  // frame file exists; the first row that is not so, and everything after it, is torn.
  RecoveryResult result;
  std::size_t keep = 0;
  std::size_t pos = 0;
  bool header = true;
  std::int64_t total_rows = 0;
  bool torn = false;
  while (pos < text.size()) {
    const std::size_t nl = text.find('\n', pos);
    const bool whole = nl != std::string::npos;
    const std::string line = text.substr(pos, whole ? nl - pos : std::string::npos);
    const std::size_t next = whole ? nl + 1 : text.size();
    if (header) {
      if (!whole) throw camera::RecordingError(index.string() + ":1: the header is cut short; nothing to recover");
      header = false;
      keep = next;
      pos = next;
      continue;
    }
    ++total_rows;
    if (!torn) {
      bool ok = whole;
      if (ok) {
        const std::size_t comma = line.find(',');
        try {
          std::size_t used = 0;
          const std::string first = line.substr(0, comma);
          ok = comma != std::string::npos && std::stoll(first, &used) == result.frames && used == first.size() &&
               fs::exists(camera::framePath(dir, result.frames));
        } catch (const std::exception&) {
          ok = false;
        }
      }
      if (ok) {
        ++result.frames;
        keep = next;
      } else {
        torn = true;
      }
    }
    pos = next;
  }
  result.torn_rows = total_rows - result.frames;
  if (keep < text.size()) {
    fs::resize_file(index, keep);
    core::syncPathOrThrow<camera::RecordingError>(index);
  }
  for (const fs::directory_entry& e : fs::directory_iterator(root / "frames")) {
    const std::string name = e.path().filename().string();
    std::int64_t n = -1;
    if (name.size() == 10 && name.ends_with(".png")) {
      try {
        n = std::stoll(name.substr(0, 6));
      } catch (const std::exception&) {
        n = -1;
      }
    }
    if (n < 0 || n >= result.frames) {
      fs::remove(e.path());
      ++result.stray_frames;
    }
  }
  core::syncPathOrThrow<camera::RecordingError>(root / "frames", true);
  meta.frames = result.frames;
  camera::writeRecordingYaml(dir, meta);
  fs::remove(root / kPartialHeader);
  camera::RecordingReader check(dir);  // throws if the result is not a valid recording
  (void)check;
  return result;
}

}  // namespace linenav::pipeline
