// SPDX-License-Identifier: MIT
// Image folder import: natural order, grey conversion, poses paired by frame number and kept
// in full, errors that name the file, and no recording left behind by a failed or killed
// import.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "linenav/drivers/camera/image_import.hpp"
#include "linenav/drivers/camera/recording.hpp"

extern char** environ;

namespace linenav::camera {
namespace {

namespace fs = std::filesystem;

class TempDir {
 public:
  explicit TempDir(const std::string& tag)
      : path_(fs::temp_directory_path() / ("linenav-import-" + tag + "-" + std::to_string(::getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_ / "images");
    fs::create_directories(path_ / "poses");
  }
  ~TempDir() { fs::remove_all(path_); }
  [[nodiscard]] fs::path images() const { return path_ / "images"; }
  [[nodiscard]] fs::path poses() const { return path_ / "poses"; }
  [[nodiscard]] fs::path out() const { return path_ / "rec"; }
  [[nodiscard]] const fs::path& root() const { return path_; }
  fs::path write(const fs::path& rel, const std::string& text) const {
    std::ofstream(path_ / rel) << text;
    return path_ / rel;
  }
  // Pinhole camera as the JSON of the mononav data set lays it out, without image size.
  [[nodiscard]] fs::path intrinsicsJson(double k1 = 0.1) const {
    return write("intrinsics.json",
                 "{\"CameraMatrix\": [[200.0, 0.0, 80.0], [0.0, 201.0, 60.0], [0.0, 0.0, 1.0]],"
                 " \"DistortionCoefficients\": [" +
                     std::to_string(k1) + ", -0.01, 0.0, 0.0, 0.0]}");
  }

 private:
  fs::path path_;
};

// A 160x120 colour image whose grey value encodes `value`.
cv::Mat colourFrame(int value, cv::Size size = {160, 120}) {
  cv::Mat img(size, CV_8UC3, cv::Scalar(value, value / 2, 255 - value));
  cv::rectangle(img, {10, 10, 40, 30}, cv::Scalar(255, 255, 255), cv::FILLED);
  return img;
}

std::string poseText(double x, double z, double yaw) {
  // Camera y axis along world +y (down), turning about it by `yaw`.
  const double c = std::cos(yaw);
  const double s = std::sin(yaw);
  char buf[512];
  std::snprintf(buf, sizeof buf, "%.17g 0 %.17g %.17g\n0 1 0 -1.0\n%.17g 0 %.17g %.17g\n0 0 0 1\n", c, s, x, -s, c, z);
  return buf;
}

std::string errorOf(const ImportOptions& o) {
  try {
    (void)importImages(o);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "no error";
}

ImportOptions optionsFor(const TempDir& d) {
  ImportOptions o;
  o.images = d.images();
  o.intrinsics = d.intrinsicsJson();
  o.out = d.out();
  o.rate_hz = 5.0;
  return o;
}

TEST(ImageImport, NaturalOrderComparesDigitRunsByValue) {
  EXPECT_TRUE(naturalLess("f2.png", "f10.png"));
  EXPECT_FALSE(naturalLess("f10.png", "f2.png"));
  EXPECT_TRUE(naturalLess("frame-000009.jpg", "frame-000010.jpg"));
  EXPECT_TRUE(naturalLess("a.png", "a1.png"));
  EXPECT_TRUE(naturalLess("cam1_7.png", "cam2_1.png"));
  EXPECT_TRUE(naturalLess("x01.png", "x1.png"));  // same value: more leading zeros first
  EXPECT_FALSE(naturalLess("x1.png", "x1.png"));
  EXPECT_TRUE(naturalLess("n99999999999999999999998", "n99999999999999999999999"));  // no overflow
}

TEST(ImageImport, FrameNumberIsTheLastDigitRunOfTheName) {
  EXPECT_EQ(frameNumber("crazyflie_frame-000012.rgb.jpg"), 12);
  EXPECT_EQ(frameNumber("crazyflie_frame-000012.pose.txt"), 12);
  EXPECT_EQ(frameNumber("cam2_0031.png"), 31);
  EXPECT_EQ(frameNumber("image.png"), std::nullopt);
}

TEST(ImageImport, ColourImagesBecomeGreyFramesInNumericOrder) {
  TempDir d("order");
  // Written out of order, named so that byte order would put f10 first.
  for (int n : {10, 1, 2})
    ASSERT_TRUE(cv::imwrite((d.images() / ("f" + std::to_string(n) + ".png")).string(), colourFrame(20 * n)));
  cv::imwrite((d.images() / "f3.jpg").string(), colourFrame(60), {cv::IMWRITE_JPEG_QUALITY, 100});
  cv::Mat pgm;
  cv::cvtColor(colourFrame(140), pgm, cv::COLOR_BGR2GRAY);
  cv::imwrite((d.images() / "f7.pgm").string(), pgm);
  d.write("images/notes.txt", "not an image, ignored");

  const ImportResult r = importImages(optionsFor(d));
  EXPECT_EQ(r.frames, 5);
  EXPECT_FALSE(r.poses);
  const RecordingReader rec(d.out().string());
  ASSERT_EQ(rec.size(), 5U);
  EXPECT_EQ(rec.meta().intrinsics.width, 160);
  EXPECT_EQ(rec.meta().intrinsics.height, 120);
  EXPECT_DOUBLE_EQ(rec.meta().intrinsics.fx, 200.0);
  EXPECT_DOUBLE_EQ(rec.meta().intrinsics.distortion[0], 0.1);
  EXPECT_DOUBLE_EQ(rec.meta().rate_hz, 5.0);
  const int expected[] = {1, 2, 3, 7, 10};
  for (std::size_t i = 0; i < rec.size(); ++i) {
    EXPECT_EQ(rec.rows()[i].capture_ns, static_cast<std::int64_t>(i) * 200'000'000);
    EXPECT_EQ(frameNumber(r.images[i]), expected[i]);
    cv::Mat frame;
    rec.frame(i, frame);
    ASSERT_EQ(frame.type(), CV_8UC1);
    cv::Mat want;
    cv::cvtColor(colourFrame(20 * expected[i]), want, cv::COLOR_BGR2GRAY);
    // JPEG is lossy (chroma subsampling blurs the colour edges); PNG and PGM are exact.
    if (expected[i] == 3) {
      EXPECT_LE(cv::norm(frame, want, cv::NORM_L1) / static_cast<double>(frame.total()), 2.0) << "frame " << i;
    } else {
      EXPECT_EQ(cv::norm(frame, want, cv::NORM_INF), 0.0) << "frame " << i;
    }
  }
  EXPECT_FALSE(rec.rows()[0].ground_truth);
  EXPECT_FALSE(rec.rows()[0].camera_to_world);
}

TEST(ImageImport, PosesArePairedByFrameNumberAndKeptInFull) {
  TempDir d("poses");
  for (int n = 0; n < 3; ++n) {
    cv::imwrite((d.images() / ("frame-" + std::to_string(n) + ".rgb.jpg")).string(), colourFrame(50 + n));
    d.write(fs::path("poses") / ("frame-" + std::to_string(n) + ".pose.txt"), poseText(0.5 * n, 2.0 * n, 0.3 * n));
  }
  ImportOptions o = optionsFor(d);
  o.poses = d.poses();
  const ImportResult r = importImages(o);
  EXPECT_TRUE(r.poses);
  const RecordingReader rec(d.out().string());
  ASSERT_EQ(rec.size(), 3U);
  for (std::size_t i = 0; i < 3; ++i) {
    const RecordingRow& row = rec.rows()[i];
    ASSERT_TRUE(row.camera_to_world);
    EXPECT_DOUBLE_EQ((*row.camera_to_world)(0, 3), 0.5 * static_cast<double>(i));
    EXPECT_DOUBLE_EQ((*row.camera_to_world)(2, 3), 2.0 * static_cast<double>(i));
    EXPECT_DOUBLE_EQ((*row.camera_to_world)(0, 0), std::cos(0.3 * static_cast<double>(i)));
    ASSERT_TRUE(row.ground_truth);
  }
  // Camera y along world +y (down): the plane is (x, z) with up = -y; the optical axis of
  // frame 0 is world +z, and a positive rotation about +y (down) is a right turn: the
  // heading drops by it.
  const core::Pose2 p0 = *rec.rows()[0].ground_truth;
  const core::Pose2 p2 = *rec.rows()[2].ground_truth;
  // index.csv keeps 9 significant digits.
  EXPECT_NEAR(p2.x, 1.0, 1e-7);
  EXPECT_NEAR(p2.y, 4.0, 1e-7);
  EXPECT_NEAR(p0.theta, M_PI / 2, 1e-7);
  EXPECT_NEAR(core::wrapAngle(p2.theta - p0.theta), -0.6, 1e-7);
}

std::string readerErrorOf(const fs::path& dir) {
  try {
    (void)RecordingReader(dir.string());
  } catch (const RecordingError& e) {
    return e.what();
  }
  return "no error";
}

TEST(RecordingPoses, ReaderRefusesAPosesFileThatDoesNotMatchTheIndex) {
  TempDir d("posesfile");
  for (int n = 0; n < 3; ++n) {
    cv::imwrite((d.images() / ("f" + std::to_string(n) + ".png")).string(), colourFrame(10 * n));
    d.write(fs::path("poses") / ("f" + std::to_string(n) + ".txt"), poseText(0, n, 0));
  }
  ImportOptions o = optionsFor(d);
  o.poses = d.poses();
  (void)importImages(o);
  const RecordingMeta meta = RecordingReader(d.out().string()).meta();
  const fs::path csv = d.out() / "poses.csv";
  std::vector<std::string> lines;
  {
    std::ifstream in(csv);
    for (std::string l; std::getline(in, l);) lines.push_back(l);
  }
  ASSERT_EQ(lines.size(), 4U);
  // Each edit is followed by a new manifest, so the check of the content is what refuses it.
  auto rewrite = [&](const std::vector<std::string>& ls) {
    {
      std::ofstream out(csv);
      for (const std::string& l : ls) out << l << '\n';
    }
    writeRecordingYaml(d.out().string(), meta);
  };
  rewrite({lines[0], lines[1], lines[2]});
  std::string e = readerErrorOf(d.out());
  EXPECT_NE(e.find("poses.csv: has 2 poses but index.csv has 3 frames"), std::string::npos) << e;
  rewrite({lines[0], lines[1], lines[3], lines[2]});
  e = readerErrorOf(d.out());
  EXPECT_NE(e.find("poses.csv:3: frame = '2': expected 1"), std::string::npos) << e;
  std::string bad = lines[2];
  bad.replace(bad.find(','), 2, ",x");
  rewrite({lines[0], lines[1], bad, lines[3]});
  e = readerErrorOf(d.out());
  EXPECT_NE(e.find("poses.csv:3: field 2 = 'x"), std::string::npos) << e;
  rewrite(lines);
  EXPECT_EQ(readerErrorOf(d.out()), "no error");
  // Without a new manifest, any edit is refused by the checksum.
  { std::ofstream(csv, std::ios::app) << "\n"; }
  e = readerErrorOf(d.out());
  EXPECT_NE(e.find("poses.csv: "), std::string::npos) << e;
  EXPECT_NE(e.find("manifest.files[1]"), std::string::npos) << e;
}

TEST(RecordingPoses, WriterRefusesRowsWithAndWithoutPosesMixed) {
  TempDir d("posesmix");
  RecordingWriter w((d.root() / "mixed").string());
  const cv::Mat img(8, 8, CV_8UC1, cv::Scalar(0));
  RecordingRow row;
  row.camera_to_world = cv::Matx44d::eye();
  w.write(img, row);
  row.camera_to_world.reset();
  EXPECT_THROW(w.write(img, row), RecordingError);
}

TEST(ImageImport, RefusesAnEmptyFolderNamingIt) {
  TempDir d("empty");
  d.write("images/readme.txt", "no images here");
  const std::string e = errorOf(optionsFor(d));
  EXPECT_NE(e.find(d.images().string()), std::string::npos) << e;
  EXPECT_NE(e.find("no images"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(d.out()));
}

TEST(ImageImport, RefusesAnUnreadableImageNamingIt) {
  TempDir d("unreadable");
  cv::imwrite((d.images() / "a1.png").string(), colourFrame(10));
  const fs::path bad = d.write("images/a2.jpg", "this is not a jpeg");
  cv::imwrite((d.images() / "a3.png").string(), colourFrame(30));
  const std::string e = errorOf(optionsFor(d));
  EXPECT_NE(e.find(bad.string()), std::string::npos) << e;
  EXPECT_NE(e.find("cannot be read"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(d.out()));
}

TEST(ImageImport, RefusesMixedSizesNamingBothFilesAndLeavesNothing) {
  TempDir d("sizes");
  cv::imwrite((d.images() / "a1.png").string(), colourFrame(10));
  cv::imwrite((d.images() / "a2.png").string(), colourFrame(20));
  cv::imwrite((d.images() / "a3.png").string(), colourFrame(30, {320, 240}));
  const std::string e = errorOf(optionsFor(d));
  EXPECT_NE(e.find("a3.png: is 320x240"), std::string::npos) << e;
  EXPECT_NE(e.find("a1.png is 160x120"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(d.out()));
  for (const fs::directory_entry& entry : fs::directory_iterator(d.root())) {
    EXPECT_EQ(entry.path().filename().string().find(".importing"), std::string::npos) << entry.path();
  }
}

TEST(ImageImport, RefusesABadCalibrationNamingFileAndField) {
  TempDir d("calib");
  cv::imwrite((d.images() / "a1.png").string(), colourFrame(10));
  ImportOptions o = optionsFor(d);
  o.intrinsics = d.write("broken.json", "{\"DistortionCoefficients\": [0, 0, 0, 0, 0]}");
  std::string e = errorOf(o);
  EXPECT_NE(e.find("broken.json"), std::string::npos) << e;
  EXPECT_NE(e.find("camera_matrix"), std::string::npos) << e;
  // A calibration for another image size.
  o.intrinsics = d.write("other.json",
                         "{\"CameraMatrix\": [[200, 0, 80], [0, 200, 60], [0, 0, 1]],"
                         " \"ImageSize\": [640, 480]}");
  e = errorOf(o);
  EXPECT_NE(e.find("other.json: calibrated for 640x480"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(d.out()));
}

TEST(ImageImport, RefusesPosesThatDoNotPairWithTheImages) {
  TempDir d("posebad");
  for (int n = 0; n < 3; ++n)
    cv::imwrite((d.images() / ("f" + std::to_string(n) + ".png")).string(), colourFrame(10 * n));
  ImportOptions o = optionsFor(d);
  o.poses = d.poses();
  d.write("poses/f0.txt", poseText(0, 0, 0));
  d.write("poses/f1.txt", poseText(0, 1, 0));
  std::string e = errorOf(o);
  EXPECT_NE(e.find("2 pose files for 3 images"), std::string::npos) << e;

  d.write("poses/f5.txt", poseText(0, 2, 0));
  e = errorOf(o);
  EXPECT_NE(e.find("f2.png: no pose file with frame number 2"), std::string::npos) << e;

  fs::remove(d.poses() / "f5.txt");
  d.write("poses/f2.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0\n");
  e = errorOf(o);
  EXPECT_NE(e.find("f2.txt: expected 16 numbers"), std::string::npos) << e;
  EXPECT_NE(e.find("found 15"), std::string::npos) << e;

  d.write("poses/f2.txt", "1 0 0 0\n0 1 0 0\n0 0 1 zero\n0 0 0 1\n");
  e = errorOf(o);
  EXPECT_NE(e.find("f2.txt: number 12 = 'zero'"), std::string::npos) << e;

  d.write("poses/f2.txt", "2 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
  e = errorOf(o);
  EXPECT_NE(e.find("f2.txt: the 3x3 rotation part is not a rotation"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(d.out()));
}

TEST(ImageImport, NeverReplacesAnExistingDirectory) {
  TempDir d("exists");
  cv::imwrite((d.images() / "a1.png").string(), colourFrame(10));
  fs::create_directories(d.out());
  d.write("rec/keep.txt", "user data");
  const std::string e = errorOf(optionsFor(d));
  EXPECT_NE(e.find("already exists"), std::string::npos) << e;
  EXPECT_TRUE(fs::exists(d.out() / "keep.txt"));
}

TEST(ImageImport, AKilledImportLeavesNoRecordingAtTheTarget) {
  TempDir d("killed");
  for (int n = 0; n < 400; ++n) {
    cv::Mat img(240, 320, CV_8UC1);
    cv::randu(img, 0, 255);  // incompressible: every frame costs a real PNG write
    cv::imwrite((d.images() / ("f" + std::to_string(n) + ".png")).string(), img);
  }
  const fs::path intrinsics = d.write("k.yaml",
                                      "%YAML:1.0\ncamera_matrix: !!opencv-matrix\n  rows: 3\n  cols: 3\n"
                                      "  dt: d\n  data: [300, 0, 160, 0, 300, 120, 0, 0, 1]\n");
  std::string images = d.images().string();
  std::string k = intrinsics.string();
  std::string out = d.out().string();
  std::string exe = LINENAV_IMPORT_CHILD;
  char* argv[] = {exe.data(), images.data(), k.data(), out.data(), nullptr};
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, exe.c_str(), nullptr, nullptr, argv, environ), 0);
  // Kill it once it has written a few frames into its temporary directory.
  const fs::path partial = d.root() / (".rec.importing-" + std::to_string(pid)) / "frames" / "000005.png";
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!fs::exists(partial) && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_TRUE(fs::exists(partial)) << "the import never started writing";
  ::kill(pid, SIGKILL);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the import finished before it was killed; the test proves nothing";
  EXPECT_FALSE(fs::exists(d.out()));
  // What it left is hidden and refused as incomplete.
  const fs::path leftover = partial.parent_path().parent_path();
  EXPECT_THROW((void)RecordingReader(leftover.string()), RecordingError);
  // The next import to the same target removes it (its process is gone) and succeeds.
  fs::create_directories(d.root() / "few");
  for (int n = 0; n < 2; ++n) {
    ASSERT_TRUE(cv::imwrite((d.root() / "few" / ("f" + std::to_string(n) + ".png")).string(),
                            cv::Mat(240, 320, CV_8UC1, cv::Scalar(40 * n))));
  }
  ImportOptions again;
  again.images = d.root() / "few";
  again.intrinsics = intrinsics;
  again.out = d.out();
  (void)importImages(again);
  EXPECT_FALSE(fs::exists(leftover));
  EXPECT_EQ(RecordingReader(d.out().string()).size(), 2U);
}

TEST(ImageImport, GreyPngsAreStoredByteForByteAndOthersConverted) {
  TempDir d("copy");
  std::vector<std::string> sources;
  for (int n = 0; n < 6; ++n) {
    cv::Mat grey;
    cv::cvtColor(colourFrame(30 * n), grey, cv::COLOR_BGR2GRAY);
    const fs::path file = d.images() / ("g" + std::to_string(n) + ".png");
    // Compression 9: not what the recorder writes, so a copy is told from a re-encoding.
    ASSERT_TRUE(cv::imwrite(file.string(), n == 4 ? colourFrame(30 * n) : grey, {cv::IMWRITE_PNG_COMPRESSION, 9}));
    std::ifstream in(file, std::ios::binary);
    sources.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  ImportOptions o = optionsFor(d);
  o.threads = 3;
  o.batch_frames = 2;
  const ImportResult r = importImages(o);
  EXPECT_EQ(r.copied, 5);
  EXPECT_EQ(r.encoded, 1);
  EXPECT_EQ(r.threads, 3);
  EXPECT_EQ(r.syncs, 4);  // after frames 2, 4, 6, and the final one
  const RecordingReader rec(d.out().string());
  for (std::size_t i = 0; i < rec.size(); ++i) {
    std::ifstream in(framePath(d.out().string(), static_cast<std::int64_t>(i)), std::ios::binary);
    const std::string stored((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (i == 4) {
      EXPECT_NE(stored, sources[i]) << "a colour PNG must be converted";
    } else {
      EXPECT_EQ(stored, sources[i]) << "frame " << i;
    }
    cv::Mat frame;
    rec.frame(i, frame);
    cv::Mat want;
    cv::cvtColor(colourFrame(30 * static_cast<int>(i)), want, cv::COLOR_BGR2GRAY);
    EXPECT_EQ(cv::norm(frame, want, cv::NORM_INF), 0.0) << "frame " << i;
  }
}

TEST(ImageImport, ReportsTheDistortionItKeptAndTheKeyItCameFrom) {
  TempDir d("distortion");
  cv::imwrite((d.images() / "a1.png").string(), colourFrame(10));
  ImportOptions o = optionsFor(d);
  o.intrinsics = d.write("script.json",
                         "{\"camera_matrix\": [[200, 0, 80], [0, 201, 60], [0, 0, 1]],"
                         " \"dist_coeffs\": [[-0.3, 0.1, 0.001, 0.002, -0.02]], \"resolution\": [160, 120]}");
  const ImportResult r = importImages(o);
  EXPECT_EQ(r.intrinsics.distortion, (std::array<double, 5>{-0.3, 0.1, 0.001, 0.002, -0.02}));
  EXPECT_EQ(describeDistortion(r.calibration), "k1 -0.3 k2 0.1 p1 0.001 p2 0.002 k3 -0.02 (from dist_coeffs)");
  EXPECT_DOUBLE_EQ(RecordingReader(d.out().string()).meta().intrinsics.distortion[0], -0.3);
}

}  // namespace
}  // namespace linenav::camera
