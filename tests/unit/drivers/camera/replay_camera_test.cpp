// SPDX-License-Identifier: MIT
// ReplayCamera gives back what was recorded, in order, then End; bad recordings fail at open.
#include <gtest/gtest.h>

#include <filesystem>

#include "linenav/drivers/camera/recording.hpp"
#include "linenav/drivers/camera/replay_camera.hpp"

namespace linenav::camera {
namespace {

namespace fs = std::filesystem;

std::string makeRecording(const std::string& name, int frames, bool finish = true) {
  const std::string dir = (fs::temp_directory_path() / ("linenav_replay_" + std::to_string(::getpid()) + name)).string();
  fs::remove_all(dir);
  RecordingWriter w(dir);
  for (int i = 0; i < frames; ++i) {
    RecordingRow row;
    row.capture_ns = 5'000'000'000LL + i * 100'000'000LL;
    row.ground_truth = core::Pose2{0.01 * i, 0.0, 0.0};
    w.write(cv::Mat(24, 32, CV_8UC1, cv::Scalar(i * 20)), row);
  }
  if (finish) {
    RecordingMeta m;
    m.intrinsics = {32, 24, 25, 25, 15.5, 11.5, {}};
    m.source = "sim:room";
    w.finish(m);
  }
  return dir;
}

TEST(ReplayCamera, DeliversFramesInOrderWithGroundTruthThenEnd) {
  const std::string dir = makeRecording("order", 4);
  ReplayCamera cam(dir, {false, false});
  cv::Mat img(24, 32, CV_8UC1);
  const std::uint8_t* buffer = img.data;
  for (int i = 0; i < 4; ++i) {
    const GrabResult r = cam.grab(img, std::chrono::milliseconds(100));
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r.sequence, static_cast<std::uint64_t>(i));
    EXPECT_EQ(img.at<std::uint8_t>(5, 5), i * 20);
    EXPECT_EQ(img.data, buffer) << "written in place";
    ASSERT_TRUE(r.ground_truth);
    EXPECT_DOUBLE_EQ(r.ground_truth->x, 0.01 * i);
  }
  EXPECT_EQ(cam.grab(img, std::chrono::milliseconds(10)).status, GrabResult::Status::End);
  fs::remove_all(dir);
}

TEST(ReplayCamera, LoopingStartsOverWithTimeMovingOn) {
  const std::string dir = makeRecording("loop", 2);
  ReplayCamera cam(dir, {false, true});
  cv::Mat img;
  ASSERT_TRUE(cam.grab(img, {}).ok());
  ASSERT_TRUE(cam.grab(img, {}).ok());
  const GrabResult again = cam.grab(img, {});
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again.sequence, 0u);
  EXPECT_EQ(img.at<std::uint8_t>(0, 0), 0);
  fs::remove_all(dir);
}

TEST(ReplayCamera, PacedReplayKeepsRecordedIntervals) {
  const std::string dir = makeRecording("paced", 3);
  ReplayCamera cam(dir, {true, false});
  cv::Mat img;
  const GrabResult a = cam.grab(img, std::chrono::seconds(1));
  const GrabResult b = cam.grab(img, std::chrono::seconds(1));
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(b.capture_time - a.capture_time, std::chrono::milliseconds(100));
  // The next frame is due in 100 ms: a 1 ms timeout is a Timeout, not an error.
  EXPECT_EQ(cam.grab(img, std::chrono::milliseconds(1)).status, GrabResult::Status::Timeout);
  fs::remove_all(dir);
}

TEST(ReplayCamera, StopPausesAndStartResumesWithTheRecordedIntervals) {
  const std::string dir = makeRecording("pause", 3);
  ReplayCamera cam(dir, {true, false});
  cv::Mat img;
  const GrabResult a = cam.grab(img, std::chrono::seconds(1));
  ASSERT_TRUE(a.ok());
  cam.stop();
  EXPECT_EQ(cam.grab(img, std::chrono::milliseconds(150)).status, GrabResult::Status::Timeout);
  cam.start();
  // The frame after the pause is due at once, the one after it 100 ms later.
  const GrabResult b = cam.grab(img, std::chrono::milliseconds(0));
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(b.sequence, 1u);
  EXPECT_GE(b.capture_time - a.capture_time, std::chrono::milliseconds(150));
  const GrabResult c = cam.grab(img, std::chrono::seconds(1));
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c.capture_time - b.capture_time, std::chrono::milliseconds(100));
  fs::remove_all(dir);
}

TEST(ReplayCamera, OpenCameraRefusesAnIncompleteRecording) {
  const std::string dir = makeRecording("incomplete", 2, false);
  try {
    (void)openCamera("replay:" + dir);
    FAIL() << "expected an error";
  } catch (const CameraError& e) {
    EXPECT_NE(std::string(e.what()).find("incomplete recording"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(ReplayCamera, OpenCameraPlaysAFinishedRecording) {
  const std::string dir = makeRecording("open", 2);
  const auto cam = openCamera("replay:" + dir);
  EXPECT_EQ(cam->intrinsics().width, 32);
  EXPECT_NE(cam->describe().find("2 frames"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace linenav::camera
