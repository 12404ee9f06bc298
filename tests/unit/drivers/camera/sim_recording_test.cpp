// SPDX-License-Identifier: MIT
// A simulated teach run recorded to disk replays with the frames, odometry and ground truth
// it was recorded with; a run that collides leaves no recording.yaml behind.
#include <gtest/gtest.h>

#include <filesystem>

#include "linenav/drivers/camera/replay_camera.hpp"
#include "linenav/drivers/sim/camera/sim_camera.hpp"

namespace linenav::sim {
namespace {

namespace fs = std::filesystem;

std::string tempDir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("linenav_simrec_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  return p.string();
}

TEST(SimRecording, TeachRunRoundTripsThroughReplay) {
  TeachRecording spec;
  spec.dir = tempDir("roundtrip");
  spec.world = "room";
  spec.teach.max_frames = 6;
  spec.teach.rate_hz = 5.0;
  spec.teach.seed = 11;
  spec.teach.odometry = {0.02, 0.0, 0.002, 0.0};
  const TeachRecordingResult r = recordTeachRun(spec);
  ASSERT_TRUE(r.finished);
  EXPECT_EQ(r.frames, 6);

  camera::ReplayCamera replay(spec.dir, {false, false});
  EXPECT_EQ(replay.recording().meta().world, "room");
  EXPECT_EQ(replay.recording().meta().seed, 11u);
  EXPECT_DOUBLE_EQ(replay.recording().meta().camera_delta, 0.13);
  Renderer renderer(buildScene(loadWorld(findWorld("room"))), defaultIntrinsics());
  cv::Mat frame, expected;
  for (int i = 0; i < 6; ++i) {
    const camera::GrabResult g = replay.grab(frame, {});
    ASSERT_TRUE(g.ok()) << g.error;
    ASSERT_TRUE(g.ground_truth);
    const camera::RecordingRow& row = replay.recording().rows()[static_cast<std::size_t>(i)];
    EXPECT_EQ(row.capture_ns, i * 200'000'000LL);
    // The frame is the world seen from the recorded ground truth, bit for bit.
    renderer.render(*g.ground_truth, expected);
    EXPECT_EQ(cv::norm(frame, expected, cv::NORM_INF), 0.0) << "frame " << i;
  }
  const auto& last = replay.recording().rows().back();
  EXPECT_GT(last.ground_truth->x, 1.2) << "the robot moved";
  EXPECT_NE(last.odometry.x, last.ground_truth->x) << "odometry slips as configured";
  fs::remove_all(spec.dir);
}

TEST(SimRecording, CollidingRunIsLeftIncomplete) {
  TeachRecording spec;
  spec.dir = tempDir("collide");
  spec.world = "corridor";
  spec.teach.start_offset = {0.0, 0.8, 0.0};  // starts touching the wall
  const TeachRecordingResult r = recordTeachRun(spec);
  EXPECT_FALSE(r.finished);
  ASSERT_TRUE(r.run.collision);
  EXPECT_FALSE(fs::exists(fs::path(spec.dir) / "recording.yaml"));
  EXPECT_THROW(camera::ReplayCamera(spec.dir), camera::RecordingError);
  fs::remove_all(spec.dir);
}

}  // namespace
}  // namespace linenav::sim
