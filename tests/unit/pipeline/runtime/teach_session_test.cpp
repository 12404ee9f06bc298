// SPDX-License-Identifier: MIT
// Teach recorder: frames at record_hz with the robot's odometry, a finished recording that
// reads back, and a crashed one (the process ends without finishing, the last index row
// torn) that the reader refuses and recoverRecording() completes with every whole row.
#include "linenav/pipeline/runtime/teach_session.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <thread>

namespace linenav::pipeline {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

// 100 frames per second of a flat gray whose value is the frame number (mod 256).
class CountingCamera final : public camera::Camera {
 public:
  CountingCamera() {
    K_.width = 64;
    K_.height = 48;
    K_.fx = K_.fy = 50.0;
    K_.cx = 32.0;
    K_.cy = 24.0;
  }
  camera::GrabResult grab(cv::Mat& out, core::Duration) override {
    core::sleepUntil(core::now() + 10ms);
    out.setTo(cv::Scalar(static_cast<double>(sequence_ % 256)));
    camera::GrabResult r;
    r.status = camera::GrabResult::Status::Ok;
    r.capture_time = core::now();
    r.sequence = sequence_++;
    return r;
  }
  const core::Intrinsics& intrinsics() const override { return K_; }
  std::string describe() const override { return "counting"; }

 private:
  core::Intrinsics K_;
  std::uint64_t sequence_ = 0;
};

// Integrates the commanded velocity so odometry moves with the driver.
class FakeRobot final : public pioneer::Robot {
 public:
  void connect() override {}
  void disconnect() noexcept override {}
  void command(core::VelocityCommand c) noexcept override { v_.store(c.v); }
  void commandWheels(double, double) noexcept override {}
  void stop() noexcept override { v_.store(0.0); }
  void emergencyStop() noexcept override { v_.store(0.0); }
  void enableMotors(bool) noexcept override {}
  pioneer::RobotState state() const noexcept override {
    pioneer::RobotState s;
    s.link = pioneer::LinkState::kConnected;
    s.v = v_.load();
    s.pose.x = s.v * core::toSeconds(core::now() - start_);
    return s;
  }
  pioneer::RobotIdentity identity() const override { return {}; }

 private:
  std::atomic<double> v_{0.0};
  core::Timestamp start_ = core::now();
};

fs::path freshDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("linenav-teach-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

TeachSessionOptions options(const fs::path& dir) {
  TeachSessionOptions o;
  o.dir = dir.string();
  o.record_hz = 20.0;
  o.meta.source = "counting";
  return o;
}

TEST(TeachSession, RecordsAtTheRecordRateWithOdometryAndFinishesARecordingThatReadsBack) {
  const fs::path dir = freshDir("finish");
  CountingCamera cam;
  FakeRobot robot;
  TeachSession s(options(dir), cam, robot, [](core::Timestamp) { return core::VelocityCommand{0.2, 0.0}; });
  EXPECT_TRUE(fs::exists(dir / kPartialHeader));
  s.start();
  std::this_thread::sleep_for(1s);
  const std::int64_t n = s.finish();
  const camera::RecordingReader r(dir.string());
  EXPECT_EQ(static_cast<std::int64_t>(r.size()), n);
  EXPECT_GE(n, 16);  // 20 Hz for 1 s
  EXPECT_LE(n, 22);
  EXPECT_DOUBLE_EQ(r.meta().rate_hz, 20.0);
  EXPECT_GT(r.rows().back().odometry.x, 0.1) << "the row carries the robot's odometry";
  EXPECT_DOUBLE_EQ(r.rows().back().v, 0.2);
  EXPECT_FALSE(fs::exists(dir / kPartialHeader));
  fs::remove_all(dir);
}

TEST(TeachSession, DriverThatFinishesStopsTheRobot) {
  const fs::path dir = freshDir("done");
  CountingCamera cam;
  FakeRobot robot;
  std::atomic<int> calls{0};
  TeachSession s(options(dir), cam, robot, [&](core::Timestamp) -> std::optional<core::VelocityCommand> {
    if (++calls > 5) return std::nullopt;
    return core::VelocityCommand{0.3, 0.0};
  });
  s.start();
  for (int i = 0; i < 100 && !s.driverDone(); ++i) std::this_thread::sleep_for(10ms);
  EXPECT_TRUE(s.driverDone());
  EXPECT_DOUBLE_EQ(robot.state().v, 0.0);
  (void)s.finish();
  fs::remove_all(dir);
}

TEST(TeachSession, CrashedRecordingIsRefusedThenRecoveredUpToTheLastWholeRow) {
  const fs::path dir = freshDir("crash");
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // The child records and then ends at once, as a crash would: no finish(), no destructors.
    CountingCamera cam;
    FakeRobot robot;
    auto* s = new TeachSession(options(dir), cam, robot, [](core::Timestamp) { return core::VelocityCommand{0.1, 0.0}; });
    s->start();
    while (s->framesWritten() < 8) std::this_thread::sleep_for(5ms);
    const std::uint64_t n = s->framesWritten();
    (void)!::write(fds[1], &n, sizeof n);
    ::_exit(0);
  }
  std::uint64_t reported = 0;
  ASSERT_EQ(::read(fds[0], &reported, sizeof reported), static_cast<ssize_t>(sizeof reported));
  int status = 0;
  ::waitpid(child, &status, 0);
  ::close(fds[0]);
  ::close(fds[1]);

  // A power cut in the middle of the next row: a torn line without its newline, and a
  // frame file of the row that was never written.
  std::int64_t whole = -1;  // data rows
  {
    std::ifstream in(dir / "index.csv");
    std::string line;
    while (std::getline(in, line)) ++whole;
  }
  ASSERT_GE(whole, static_cast<std::int64_t>(reported));
  { std::ofstream(dir / "index.csv", std::ios::app) << whole << ",123456,0.5"; }
  fs::copy_file(camera::framePath(dir.string(), 0), camera::framePath(dir.string(), whole));

  EXPECT_THROW(camera::RecordingReader{dir.string()}, camera::RecordingError);
  const RecoveryResult r = recoverRecording(dir.string());
  EXPECT_EQ(r.frames, whole);
  EXPECT_EQ(r.torn_rows, 1);
  EXPECT_GE(r.stray_frames, 1);
  const camera::RecordingReader rec(dir.string());
  EXPECT_EQ(static_cast<std::int64_t>(rec.size()), whole);
  cv::Mat last;
  rec.frame(rec.size() - 1, last);
  EXPECT_EQ(last.cols, 64);
  EXPECT_THROW((void)recoverRecording(dir.string()), camera::RecordingError) << "a complete recording is left alone";
  fs::remove_all(dir);
}

}  // namespace
}  // namespace linenav::pipeline
