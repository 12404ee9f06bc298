// Recordings round-trip exactly, and damaged ones are refused with the file and line at fault.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "linenav/drivers/camera/recording.hpp"

namespace linenav::camera {
namespace {

namespace fs = std::filesystem;

class RecordingTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (fs::temp_directory_path() / ("linenav_rec_" + std::to_string(::getpid()) + "_" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name()))
               .string();
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  cv::Mat frame(int i) {
    cv::Mat img(48, 64, CV_8UC1, cv::Scalar(10 * i));
    cv::line(img, {0, i}, {63, 47 - i}, cv::Scalar(255), 1);
    return img;
  }

  RecordingMeta writeThree(bool with_truth = true) {
    RecordingWriter w(dir_);
    for (int i = 0; i < 3; ++i) {
      RecordingRow row;
      row.capture_ns = 1000000000LL + i * 100000000LL;
      row.odometry = {0.1 * i, -0.01 * i, 0.001 * i};
      row.v = 0.15;
      row.omega = -0.02 * i;
      if (with_truth) row.ground_truth = core::Pose2{0.1 * i + 0.003, 0.0, 0.002};
      w.write(frame(i), row);
    }
    RecordingMeta meta;
    meta.intrinsics = {64, 48, 50.0, 51.0, 31.5, 23.5, {-0.1, 0.01, 0, 0, 0}};
    meta.source = "sim:corridor";
    meta.world = "corridor";
    meta.seed = 42;
    meta.rate_hz = 10.0;
    meta.camera_height = 0.5;
    meta.camera_delta = 0.13;
    w.finish(meta);
    return meta;
  }

  void rewriteIndexLine(int line_no, const std::string& text) {
    std::ifstream in(fs::path(dir_) / "index.csv");
    std::vector<std::string> lines;
    for (std::string l; std::getline(in, l);) lines.push_back(l);
    lines.at(static_cast<std::size_t>(line_no - 1)) = text;
    std::ofstream out(fs::path(dir_) / "index.csv");
    for (const auto& l : lines) out << l << '\n';
  }

  std::string openError() {
    try {
      RecordingReader r(dir_);
    } catch (const RecordingError& e) {
      return e.what();
    }
    return "";
  }

  std::string dir_;
};

TEST_F(RecordingTest, RoundTripKeepsFramesRowsAndMetadata) {
  const RecordingMeta written = writeThree();
  RecordingReader r(dir_);
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r.meta().frames, 3);
  EXPECT_EQ(r.meta().source, "sim:corridor");
  EXPECT_EQ(r.meta().world, "corridor");
  EXPECT_EQ(r.meta().seed, 42u);
  EXPECT_EQ(r.meta().intrinsics.width, 64);
  EXPECT_DOUBLE_EQ(r.meta().intrinsics.fy, 51.0);
  EXPECT_DOUBLE_EQ(r.meta().intrinsics.distortion[0], -0.1);
  EXPECT_DOUBLE_EQ(r.meta().camera_delta, 0.13);
  EXPECT_FALSE(r.meta().date.empty());
  for (int i = 0; i < 3; ++i) {
    const RecordingRow& row = r.rows()[static_cast<std::size_t>(i)];
    EXPECT_EQ(row.frame, i);
    EXPECT_EQ(row.capture_ns, 1000000000LL + i * 100000000LL);
    EXPECT_DOUBLE_EQ(row.odometry.x, 0.1 * i);
    EXPECT_DOUBLE_EQ(row.omega, -0.02 * i);
    ASSERT_TRUE(row.ground_truth);
    EXPECT_DOUBLE_EQ(row.ground_truth->x, 0.1 * i + 0.003);
    cv::Mat img;
    r.frame(static_cast<std::size_t>(i), img);
    EXPECT_EQ(cv::norm(img, frame(i), cv::NORM_INF), 0.0) << "PNG frames are lossless";
  }
}

TEST_F(RecordingTest, RealRecordingsHaveNoGroundTruth) {
  writeThree(false);
  RecordingReader r(dir_);
  EXPECT_FALSE(r.rows()[1].ground_truth.has_value());
}

TEST_F(RecordingTest, UnfinishedRecordingIsIncomplete) {
  {
    RecordingWriter w(dir_);
    w.write(frame(0), {});
  }  // no finish(): the recorder died
  const std::string e = openError();
  EXPECT_NE(e.find("incomplete recording"), std::string::npos) << e;
  EXPECT_NE(e.find("recording.yaml"), std::string::npos) << e;
}

TEST_F(RecordingTest, MalformedRowNamesFileLineAndField) {
  writeThree();
  rewriteIndexLine(3, "1,1100000000,0.1,abc,0.001,0.15,-0.02,0.103,0,0.002");
  const std::string e = openError();
  EXPECT_NE(e.find("index.csv:3"), std::string::npos) << e;
  EXPECT_NE(e.find("odom_y = 'abc'"), std::string::npos) << e;
}

TEST_F(RecordingTest, ShortRowIsRefused) {
  writeThree();
  rewriteIndexLine(4, "2,1200000000,0.2");
  const std::string e = openError();
  EXPECT_NE(e.find("index.csv:4: expected 10 comma-separated fields, got 3"), std::string::npos) << e;
}

TEST_F(RecordingTest, MissingFrameIsNamed) {
  writeThree();
  fs::remove(framePath(dir_, 1));
  const std::string e = openError();
  EXPECT_NE(e.find("frames/000001.png: missing frame"), std::string::npos) << e;
  EXPECT_NE(e.find("index.csv:3"), std::string::npos) << e;
}

TEST_F(RecordingTest, RowCountMustMatchMetadata) {
  writeThree();
  std::ofstream(fs::path(dir_) / "index.csv", std::ios::app) << "";
  rewriteIndexLine(4, "");
  const std::string e = openError();
  EXPECT_NE(e.find("has 2 rows but"), std::string::npos) << e;
}

TEST_F(RecordingTest, WriterRefusesToOverwriteARecording) {
  writeThree();
  EXPECT_THROW(RecordingWriter w(dir_), RecordingError);
}

}  // namespace
}  // namespace linenav::camera
