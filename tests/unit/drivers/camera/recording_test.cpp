// SPDX-License-Identifier: MIT
// Recordings round-trip exactly, and damaged, edited, truncated or swapped ones are refused
// with the file, line or field at fault; format-1 recordings are refused until upgraded.
#include "linenav/drivers/camera/recording.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "linenav/core/durable_file.hpp"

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
    meta.frames = 3;
    meta_ = meta;
    return meta;
  }

  // After a deliberate edit of index.csv or poses.csv: the manifest describes the files as
  // they are now, so what refuses them is the check of their content.
  void reseal() { writeRecordingYaml(dir_, meta_); }

  std::string readText(const std::string& name) const {
    std::ifstream in(fs::path(dir_) / name, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  void writeText(const std::string& name, const std::string& text) const {
    std::ofstream(fs::path(dir_) / name, std::ios::binary | std::ios::trunc) << text;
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
  RecordingMeta meta_;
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
  rewriteIndexLine(3, "1,1100000000,0.1,abc,0.001,0.15,-0.02,0.103,0,0.002,100,0x0000000000000000");
  reseal();
  const std::string e = openError();
  EXPECT_NE(e.find("index.csv:3"), std::string::npos) << e;
  EXPECT_NE(e.find("odom_y = 'abc'"), std::string::npos) << e;
}

TEST_F(RecordingTest, ShortRowIsRefused) {
  writeThree();
  rewriteIndexLine(4, "2,1200000000,0.2");
  reseal();
  const std::string e = openError();
  EXPECT_NE(e.find("index.csv:4: expected 12 comma-separated fields, got 3"), std::string::npos) << e;
}

TEST_F(RecordingTest, MissingFrameIsNamed) {
  writeThree();
  fs::remove(framePath(dir_, 1));
  const std::string e = openError();
  EXPECT_NE(e.find("frames/000001.png: missing (the frame of"), std::string::npos) << e;
  EXPECT_NE(e.find("index.csv:3"), std::string::npos) << e;
}

TEST_F(RecordingTest, RowCountMustMatchMetadata) {
  writeThree();
  rewriteIndexLine(4, "");
  reseal();  // with frames = 3 from the metadata
  const std::string e = openError();
  EXPECT_NE(e.find("has 2 rows but"), std::string::npos) << e;
  EXPECT_NE(e.find("manifest.frames = 3"), std::string::npos) << e;
}

TEST_F(RecordingTest, TablesEditedAfterTheRecordingFinishedAreRefused) {
  writeThree();
  const std::string index = readText("index.csv");
  std::string edited = index;
  edited[edited.size() - 30] = edited[edited.size() - 30] == '1' ? '2' : '1';
  writeText("index.csv", edited);
  std::string e = openError();
  EXPECT_NE(e.find("index.csv: checksum mismatch"), std::string::npos) << e;
  EXPECT_NE(e.find("manifest.files[0].fnv1a64"), std::string::npos) << e;
  writeText("index.csv", index.substr(0, index.size() - 1));
  e = openError();
  EXPECT_NE(e.find("index.csv: " + std::to_string(index.size() - 1) + " bytes but " + std::to_string(index.size()) +
                   " were recorded (truncated)"),
            std::string::npos)
      << e;
  writeText("index.csv", index);
  EXPECT_EQ(openError(), "");
}

TEST_F(RecordingTest, RecordingYamlWithOneByteChangedOrCutIsRefusedNamingTheSection) {
  writeThree();
  const std::string original = readText("recording.yaml");
  std::string y = original;
  const auto at = y.find("fx: 50");
  ASSERT_NE(at, std::string::npos) << y;
  y[at + 4] = '9';
  writeText("recording.yaml", y);
  std::string e = openError();
  EXPECT_NE(e.find("recording.yaml: intrinsics: changed after the file was written"), std::string::npos) << e;
  writeText("recording.yaml", original.substr(0, original.find("manifest:")));
  e = openError();
  EXPECT_NE(e.find("recording.yaml: checksum: missing"), std::string::npos) << e;
  // Every single flipped bit is refused by the seal check the reader applies first.
  for (std::size_t i = 0; i < original.size(); ++i) {
    std::string flipped = original;
    flipped[i] = static_cast<char>(flipped[i] ^ 0x02);
    EXPECT_FALSE(core::checkSeal(flipped).ok) << "byte " << i << " flipped and the seal still holds";
  }
  writeText("recording.yaml", original);
  EXPECT_EQ(openError(), "");
}

TEST_F(RecordingTest, FramesAreCheckedForTypeAndSizeOnOpenAndForTheirChecksumOnRead) {
  writeThree();
  const fs::path f1 = framePath(dir_, 1);
  const std::string png = readText("frames/000001.png");
  // A link in place of a frame (here to a device that never ends) is refused unread.
  fs::remove(f1);
  fs::create_symlink("/dev/zero", f1);
  std::string e = openError();
  EXPECT_NE(e.find("frames/000001.png: is a symbolic link"), std::string::npos) << e;
  fs::remove(f1);
  ASSERT_EQ(::mkfifo(f1.c_str(), 0600), 0);
  e = openError();
  EXPECT_NE(e.find("frames/000001.png: is a FIFO"), std::string::npos) << e;
  fs::remove(f1);
  // Another valid frame of another size.
  ASSERT_TRUE(cv::imwrite(f1.string(), cv::Mat(48, 64, CV_8UC1, cv::Scalar(7))));
  e = openError();
  EXPECT_NE(e.find("frames/000001.png: "), std::string::npos) << e;
  EXPECT_NE(e.find("were recorded"), std::string::npos) << e;
  // Same size, one byte changed: opens (no frame is read on open), refused when read.
  std::string damaged = png;
  damaged[damaged.size() / 2] = static_cast<char>(damaged[damaged.size() / 2] ^ 0x01);
  writeText("frames/000001.png", damaged);
  RecordingReader r(dir_);
  cv::Mat img;
  r.frame(0, img);
  try {
    r.frame(1, img);
    ADD_FAILURE() << "a damaged frame was decoded";
  } catch (const RecordingError& err) {
    EXPECT_NE(std::string(err.what()).find("000001.png: checksum mismatch"), std::string::npos) << err.what();
  }
}

TEST_F(RecordingTest, Format1RecordingIsRefusedUntilUpgradedThenReadsTheSame) {
  writeThree();
  RecordingReader before(dir_);
  // The same recording as format 1 wrote it: no frame columns, no manifest, no seal.
  std::string index;
  {
    std::istringstream in(readText("index.csv"));
    std::string line;
    while (std::getline(in, line)) {
      for (int k = 0; k < 2; ++k) line = line.substr(0, line.rfind(','));
      index += line + "\n";
    }
  }
  writeText("index.csv", index);
  std::string y = readText("recording.yaml");
  y = y.substr(0, y.find("manifest:"));
  const auto format = y.find("format: 2");
  ASSERT_NE(format, std::string::npos);
  y.replace(format, 9, "format: 1\nframes: 3");
  writeText("recording.yaml", y);
  std::string e = openError();
  EXPECT_NE(e.find("recording.yaml: format: recording format 1 has no checksums"), std::string::npos) << e;
  EXPECT_NE(e.find("linenav record upgrade " + dir_), std::string::npos) << e;

  const UpgradeResult u = upgradeRecording(dir_);
  EXPECT_EQ(u.frames, 3);
  EXPECT_EQ(u.from_format, 1);
  RecordingReader after(dir_);
  ASSERT_EQ(after.size(), 3U);
  EXPECT_EQ(after.meta().format, kRecordingFormat);
  EXPECT_EQ(after.meta().source, before.meta().source);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(after.rows()[i].frame_fnv1a64, before.rows()[i].frame_fnv1a64);
    EXPECT_DOUBLE_EQ(after.rows()[i].ground_truth->x, before.rows()[i].ground_truth->x);
  }
  EXPECT_THROW((void)upgradeRecording(dir_), RecordingError) << "a format-2 recording is left alone";
}

TEST_F(RecordingTest, BatchDurableWriterSyncsOncePerBatchAndAtTheEnd) {
  RecordingWriter w(dir_, Durability::batch, 4);
  for (int i = 0; i < 10; ++i) w.write(frame(i), {});
  EXPECT_EQ(w.batchSyncs(), 2);
  RecordingMeta meta;
  meta.intrinsics = {64, 48, 50.0, 51.0, 31.5, 23.5, {0, 0, 0, 0, 0}};
  w.finish(meta);
  EXPECT_EQ(w.batchSyncs(), 3);
  RecordingReader r(dir_);
  EXPECT_EQ(r.size(), 10U);
}

TEST_F(RecordingTest, WriterRefusesToOverwriteARecording) {
  writeThree();
  EXPECT_THROW(RecordingWriter w(dir_), RecordingError);
}

}  // namespace
}  // namespace linenav::camera
