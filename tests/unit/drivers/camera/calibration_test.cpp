// SPDX-License-Identifier: MIT
// Calibration files (OpenCV YAML as the calibration tool writes it, the JSON shapes of
// calibration scripts, ROS camera_info), refusal of what could hide a distortion, the file
// `camera calibrate` writes, and undistortion with precomputed maps.
#include "linenav/drivers/camera/calibration.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "linenav/drivers/camera/chessboard_calibration.hpp"

namespace linenav::camera {
namespace {

namespace fs = std::filesystem;

class TempDir {
 public:
  TempDir() : path_(fs::temp_directory_path() / ("linenav-calib-" + std::to_string(::getpid()))) {
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string write(const std::string& name, const std::string& text) const {
    const fs::path p = path_ / name;
    std::ofstream(p) << text;
    return p.string();
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

std::string errorOf(const std::string& path, cv::Size fallback = {}) {
  try {
    (void)loadIntrinsics(path, fallback);
  } catch (const CalibrationError& e) {
    return e.what();
  }
  return "no error";
}

TEST(Calibration, ReadsOpenCvCalibrationToolYaml) {
  TempDir dir;
  const std::string path = dir.file("camera.yaml");
  {
    // Written the way samples/cpp/calibration.cpp saves its result.
    cv::FileStorage out(path, cv::FileStorage::WRITE);
    out << "calibration_time"
        << "Sun Dec 13 10:00:00 2026";
    out << "image_width" << 640 << "image_height" << 480;
    out << "flags" << 0;
    out << "camera_matrix" << cv::Mat(cv::Matx33d(520.5, 0, 321.25, 0, 519.75, 240.5, 0, 0, 1));
    out << "distortion_coefficients" << cv::Mat(cv::Matx<double, 5, 1>(-0.28, 0.07, 0.001, -0.0005, 0.0));
    out << "avg_reprojection_error" << 0.21;
  }
  const core::Intrinsics in = loadIntrinsics(path);
  EXPECT_EQ(in.width, 640);
  EXPECT_EQ(in.height, 480);
  EXPECT_DOUBLE_EQ(in.fx, 520.5);
  EXPECT_DOUBLE_EQ(in.fy, 519.75);
  EXPECT_DOUBLE_EQ(in.cx, 321.25);
  EXPECT_DOUBLE_EQ(in.cy, 240.5);
  EXPECT_DOUBLE_EQ(in.distortion[0], -0.28);
  EXPECT_DOUBLE_EQ(in.distortion[1], 0.07);
  EXPECT_DOUBLE_EQ(in.distortion[2], 0.001);
  EXPECT_DOUBLE_EQ(in.distortion[3], -0.0005);
  EXPECT_DOUBLE_EQ(in.distortion[4], 0.0);
}

TEST(Calibration, ReadsJsonWithCameraMatrixAndDistortionCoefficients) {
  TempDir dir;
  // The shape of mononav-hallway/intrinsics.json (no image size in the file).
  const std::string path = dir.write("intrinsics.json", R"({
    "RMS": 0.331,
    "CameraMatrix": [[210.24118591854983, 0.0, 318.51182284207556],
                     [0.0, 211.4846805698751, 252.48457990317036],
                     [0.0, 0.0, 1.0]],
    "DistortionCoefficients": [0.19941623511989434, -0.20736409267316344, 0.0007040531507409564,
                               0.0008060182732909919, 0.047875485130274044],
    "ROI": [84, 71, 469, 350]
  })");
  const core::Intrinsics in = loadIntrinsics(path, cv::Size(640, 480));
  EXPECT_EQ(in.width, 640);
  EXPECT_EQ(in.height, 480);
  EXPECT_DOUBLE_EQ(in.fx, 210.24118591854983);
  EXPECT_DOUBLE_EQ(in.fy, 211.4846805698751);
  EXPECT_DOUBLE_EQ(in.cx, 318.51182284207556);
  EXPECT_DOUBLE_EQ(in.cy, 252.48457990317036);
  EXPECT_DOUBLE_EQ(in.distortion[0], 0.19941623511989434);
  EXPECT_DOUBLE_EQ(in.distortion[4], 0.047875485130274044);
  EXPECT_NE(errorOf(path).find("image_width: missing"), std::string::npos) << errorOf(path);
  const CalibrationFile f = readCalibration(path, cv::Size(640, 480));
  EXPECT_EQ(f.distortion_key, "DistortionCoefficients");
  EXPECT_EQ(f.ignored, (std::vector<std::string>{"RMS", "ROI"}));
  EXPECT_NE(describeDistortion(f).find("k1 0.199416"), std::string::npos) << describeDistortion(f);
}

// The shape a common OpenCV script writes (json.dump of calibrateCamera's outputs): the
// distortion nested as one row, the size as "resolution". It used to import as "no
// distortion".
TEST(Calibration, ReadsTheJsonOfCalibrationScriptsWithTheDistortionKept) {
  TempDir dir;
  const std::string path = dir.write("script.json", R"({
    "camera_matrix": [[520.5, 0.0, 321.25], [0.0, 519.75, 240.5], [0.0, 0.0, 1.0]],
    "dist_coeffs": [[-0.28, 0.07, 0.001, -0.0005, 0.01]],
    "resolution": [640, 480],
    "rms": 0.21
  })");
  const CalibrationFile f = readCalibration(path);
  EXPECT_EQ(f.intrinsics.width, 640);
  EXPECT_EQ(f.intrinsics.height, 480);
  EXPECT_DOUBLE_EQ(f.intrinsics.fx, 520.5);
  EXPECT_DOUBLE_EQ(f.intrinsics.cy, 240.5);
  const std::array<double, 5> want{-0.28, 0.07, 0.001, -0.0005, 0.01};
  EXPECT_EQ(f.intrinsics.distortion, want);
  EXPECT_EQ(f.distortion_key, "dist_coeffs");
  EXPECT_EQ(f.size_key, "resolution");
  EXPECT_EQ(describeDistortion(f), "k1 -0.28 k2 0.07 p1 0.001 p2 -0.0005 k3 0.01 (from dist_coeffs)");
}

TEST(Calibration, ReadsEveryNamingAndNestingOfTheCommonShapes) {
  TempDir dir;
  const std::array<double, 5> want{-0.2, 0.05, 0.0, 0.0, 0.0};
  const std::vector<std::pair<std::string, std::string>> files = {
      {"k_d.json", R"({"K": [500, 0, 320, 0, 501, 240, 0, 0, 1], "D": [-0.2, 0.05, 0, 0],
                      "image_width": 640, "image_height": 480})"},
      {"mtx_dist.json", R"({"mtx": [[500, 0, 320], [0, 501, 240], [0, 0, 1]],
                           "dist": [[-0.2], [0.05], [0.0], [0.0], [0.0]], "ImageSize": [640, 480]})"},
      {"camel.json", R"({"cameraMatrix": [[500, 0, 320], [0, 501, 240], [0, 0, 1]],
                        "distCoeffs": {"k1": -0.2, "k2": 0.05}, "resolution": {"width": 640, "height": 480}})"},
      {"flat.json", R"({"fx": 500, "fy": 501, "cx": 320, "cy": 240, "k1": -0.2, "k2": 0.05,
                       "width": 640, "height": 480})"},
      // A ROS camera_info file: YAML without the %YAML line, matrices as {rows, cols, data}.
      {"ros.yaml",
       "image_width: 640\nimage_height: 480\ncamera_name: narrow\ncamera_matrix:\n  rows: 3\n"
       "  cols: 3\n  data: [500, 0, 320, 0, 501, 240, 0, 0, 1]\ndistortion_model: plumb_bob\n"
       "distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [-0.2, 0.05, 0, 0, 0]\n"
       "rectification_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n"
       "projection_matrix:\n  rows: 3\n  cols: 4\n  data: [500, 0, 320, 0, 0, 501, 240, 0, 0, 0, 1, 0]\n"},
      // Both names for the same matrix, equal: one camera.
      {"both.json", R"({"K": [500, 0, 320, 0, 501, 240, 0, 0, 1], "camera_matrix": [[500, 0, 320], [0, 501, 240],
                       [0, 0, 1]], "D": [-0.2, 0.05, 0, 0, 0], "resolution": [640, 480]})"},
  };
  for (const auto& [name, text] : files) {
    const std::string path = dir.write(name, text);
    CalibrationFile f;
    try {
      f = readCalibration(path);
    } catch (const CalibrationError& e) {
      ADD_FAILURE() << name << ": " << e.what();
      continue;
    }
    EXPECT_EQ(f.intrinsics.width, 640) << name;
    EXPECT_DOUBLE_EQ(f.intrinsics.fy, 501.0) << name;
    EXPECT_DOUBLE_EQ(f.intrinsics.cx, 320.0) << name;
    EXPECT_EQ(f.intrinsics.distortion, want) << name;
    EXPECT_FALSE(f.distortion_key.empty()) << name;
  }

  // What cv::FileStorage itself writes as JSON (matrices as typed maps).
  const std::string fs_json = dir.file("fs.json");
  {
    cv::FileStorage out(fs_json, cv::FileStorage::WRITE | cv::FileStorage::FORMAT_JSON);
    out << "image_width" << 640 << "image_height" << 480;
    out << "camera_matrix" << cv::Mat(cv::Matx33d(500, 0, 320, 0, 501, 240, 0, 0, 1));
    out << "distortion_coefficients" << cv::Mat(cv::Matx<double, 1, 5>(-0.2, 0.05, 0, 0, 0));
  }
  const CalibrationFile f = readCalibration(fs_json);
  EXPECT_EQ(f.intrinsics.distortion, want);
  EXPECT_DOUBLE_EQ(f.intrinsics.fy, 501.0);
}

// A key the reader does not understand may be where a tool put the lens model: the file is
// refused naming it, never imported without it.
TEST(Calibration, RefusesAKeyThatCouldHoldADistortionNamingIt) {
  TempDir dir;
  const std::string k = R"("camera_matrix": [[500, 0, 320], [0, 501, 240], [0, 0, 1]], "resolution": [640, 480])";
  struct Case {
    std::string name;
    std::string text;
    std::string expect;
  };
  const std::vector<Case> cases = {
      {"kc.json", "{" + k + R"(, "kc": [-0.2, 0.05, 0, 0, 0]})",
       "kc: not understood, and it could hold a lens distortion"},
      {"radial.json", "{" + k + R"(, "radial_distortion": [-0.2, 0.05]})", "radial_distortion: not understood"},
      {"kalibr.json", R"({"cam0": {"intrinsics": [500, 501, 320, 240], "distortion_coeffs": [-0.2, 0.05, 0, 0]}})",
       "cam0: not understood"},
      {"fisheye.json", "{" + k + R"(, "D": [0.1, 0.01, 0.0, 0.0], "distortion_model": "equidistant"})",
       "distortion_model: = equidistant: only the radial-tangential lens model"},
      {"named.json", "{" + k + R"(, "lens_type": "wide"})", "lens_type: not understood"},
      {"inmatrix.json", R"({"camera_matrix": {"rows": 3, "cols": 3, "data": [500, 0, 320, 0, 501, 240, 0, 0, 1],
                           "distortion": [-0.2]}, "resolution": [640, 480]})",
       "camera_matrix.distortion: not understood in a matrix"},
      {"differ.json", "{" + k + R"(, "D": [-0.2, 0.05, 0, 0, 0], "dist_coeffs": [-0.3, 0.05, 0, 0, 0]})",
       "D: and dist_coeffs both give the distortion and they differ"},
      {"differ_k.json", "{" + k + R"(, "K": [510, 0, 320, 0, 501, 240, 0, 0, 1]})",
       "camera_matrix: and K both give the camera matrix and they differ"},
  };
  for (const Case& c : cases) {
    const std::string path = dir.write(c.name, c.text);
    const std::string e = errorOf(path);
    EXPECT_NE(e.find(path + ": " + c.expect), std::string::npos) << c.name << ": " << e;
  }
  // A plain string key cannot hold a distortion: read past, and listed.
  const std::string named = dir.write("name.json", "{" + k + R"(, "camera_name": "front", "operator": "jo"})");
  EXPECT_EQ(readCalibration(named).ignored, (std::vector<std::string>{"camera_name", "operator"}));
  EXPECT_EQ(describeDistortion(readCalibration(named)), "none (the file names no distortion)");
}

TEST(Calibration, WrittenCalibrationReadsBackExactly) {
  TempDir dir;
  core::Intrinsics in;
  in.width = 752;
  in.height = 480;
  in.fx = 461.123456789;
  in.fy = 460.987654321;
  in.cx = 377.5;
  in.cy = 241.25;
  in.distortion = {-0.2834, 0.0739, 0.00019, 1.76e-05, -0.0123};
  CalibrationReport report;
  report.rms_px = 0.187;
  report.views = 23;
  report.board = "chessboard:9x6:0.025";
  report.source = "v4l2:/dev/video0";
  const std::string path = dir.file("calib.yaml");
  writeCalibration(path, in, report);
  const CalibrationFile back = readCalibration(path);
  EXPECT_EQ(back.intrinsics.width, 752);
  EXPECT_EQ(back.intrinsics.height, 480);
  EXPECT_DOUBLE_EQ(back.intrinsics.fx, in.fx);
  EXPECT_DOUBLE_EQ(back.intrinsics.fy, in.fy);
  EXPECT_DOUBLE_EQ(back.intrinsics.cx, in.cx);
  EXPECT_DOUBLE_EQ(back.intrinsics.cy, in.cy);
  EXPECT_EQ(back.intrinsics.distortion, in.distortion);
  EXPECT_EQ(back.distortion_key, "distortion_coefficients");
  EXPECT_FALSE(fs::exists(path + ".tmp"));
}

TEST(Calibration, BoardSpecsAreParsedOrRefusedWithTheExpectedForm) {
  const BoardSpec b = parseBoard("chessboard:9x6:0.025");
  EXPECT_EQ(b.cols, 9);
  EXPECT_EQ(b.rows, 6);
  EXPECT_DOUBLE_EQ(b.square_m, 0.025);
  EXPECT_EQ(b.text(), "chessboard:9x6:0.025");
  for (const char* bad : {"9x6", "chessboard:9x6", "chessboard:9y6:0.02", "chessboard:9x6:2", "circles:9x6:0.02",
                          "chessboard:2x6:0.02", "chessboard:9x6:0.02mm"}) {
    try {
      (void)parseBoard(bad);
      ADD_FAILURE() << bad << " accepted";
    } catch (const CalibrationError& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("--board ") + bad), std::string::npos) << e.what();
    }
  }
}

TEST(Calibration, ReadsHandWrittenPlainYaml) {
  TempDir dir;
  const std::string path = dir.write("plain.yaml",
                                     "%YAML:1.0\n---\nimage_width: 320\nimage_height: 240\n"
                                     "camera_matrix: [[300.0, 0.0, 160.0], [0.0, 301.0, 120.0], [0.0, 0.0, 1.0]]\n"
                                     "distortion_coefficients: [0.1, -0.05, 0.0, 0.0]\n");
  const core::Intrinsics in = loadIntrinsics(path);
  EXPECT_EQ(in.width, 320);
  EXPECT_DOUBLE_EQ(in.fy, 301.0);
  EXPECT_DOUBLE_EQ(in.distortion[1], -0.05);
  EXPECT_DOUBLE_EQ(in.distortion[4], 0.0);
}

TEST(Calibration, BadFilesNameTheFileAndTheField) {
  TempDir dir;
  const std::string missing = dir.file("nope.yaml");
  EXPECT_NE(errorOf(missing).find(missing + ": cannot open calibration file"), std::string::npos) << errorOf(missing);

  const std::string garbage = dir.write("garbage.yaml", "%YAML:1.0\ncamera_matrix: [1, 2\n");
  EXPECT_NE(errorOf(garbage).find(garbage + ": "), std::string::npos) << errorOf(garbage);

  const std::string no_k = dir.write("no_k.yaml", "%YAML:1.0\nimage_width: 640\nimage_height: 480\n");
  EXPECT_NE(errorOf(no_k).find(no_k + ": camera_matrix: missing"), std::string::npos) << errorOf(no_k);

  const std::string short_k = dir.write("short_k.json", R"({"CameraMatrix": [[1, 0, 2], [0, 1, 2]]})");
  EXPECT_NE(errorOf(short_k, {640, 480}).find(short_k + ": CameraMatrix: expected 9 numbers (3x3), found 6"),
            std::string::npos)
      << errorOf(short_k, {640, 480});

  const std::string bad_d = dir.write("bad_d.json", R"({"CameraMatrix": [[300, 0, 320], [0, 300, 240], [0, 0, 1]],
                                                       "DistortionCoefficients": [0.1, 0.2, 0.3]})");
  EXPECT_NE(errorOf(bad_d, {640, 480}).find(bad_d + ": DistortionCoefficients: expected 4, 5, 8, 12 or 14"),
            std::string::npos)
      << errorOf(bad_d, {640, 480});

  const std::string rational = dir.write("rational.json", R"({"CameraMatrix": [[300, 0, 320], [0, 300, 240], [0, 0, 1]],
                                                       "DistortionCoefficients": [0.1, 0.2, 0, 0, 0, 0.5, 0, 0]})");
  EXPECT_NE(errorOf(rational, {640, 480}).find("coefficient 5 is non-zero"), std::string::npos)
      << errorOf(rational, {640, 480});

  const std::string neg_f = dir.write("neg_f.json", R"({"CameraMatrix": [[-300, 0, 320], [0, 300, 240], [0, 0, 1]]})");
  EXPECT_NE(errorOf(neg_f, {640, 480}).find(neg_f + ": CameraMatrix: focal lengths"), std::string::npos)
      << errorOf(neg_f, {640, 480});

  const std::string bad_w = dir.write("bad_w.yaml",
                                      "%YAML:1.0\nimage_width: -4\nimage_height: 480\n"
                                      "camera_matrix: [300, 0, 320, 0, 300, 240, 0, 0, 1]\n");
  EXPECT_NE(errorOf(bad_w).find(bad_w + ": image_width: = -4: must be > 0"), std::string::npos) << errorOf(bad_w);

  const std::string off = dir.write("off.yaml",
                                    "%YAML:1.0\nimage_width: 640\nimage_height: 480\n"
                                    "camera_matrix: [300, 0, 900, 0, 300, 240, 0, 0, 1]\n");
  EXPECT_NE(errorOf(off).find("principal point"), std::string::npos) << errorOf(off);
}

// A dot drawn where the lens puts a point must land, after undistortion, where the pinhole
// camera puts it.
TEST(Undistorter, MovesDistortedPointsToTheirPinholePositions) {
  core::Intrinsics in;
  in.width = 640;
  in.height = 480;
  in.fx = 300.0;
  in.fy = 302.0;
  in.cx = 318.5;
  in.cy = 242.5;
  in.distortion = {-0.3, 0.1, 0.001, -0.0005, 0.0};  // a barrel lens: tens of pixels at the edges
  const Undistorter undistort(in);
  EXPECT_FALSE(undistort.output().hasDistortion());
  EXPECT_DOUBLE_EQ(undistort.output().fx, in.fx);

  const std::vector<cv::Point2d> ideal = {
      {120.0, 90.0}, {520.0, 100.0}, {500.0, 400.0}, {150.0, 380.0}, {320.0, 250.0}};
  std::vector<cv::Point3d> rays;
  for (const auto& p : ideal) rays.emplace_back((p.x - in.cx) / in.fx, (p.y - in.cy) / in.fy, 1.0);
  std::vector<cv::Point2d> distorted;
  const cv::Mat k(cameraMatrix(in));
  const std::vector<double> coefficients(in.distortion.begin(), in.distortion.end());
  const cv::Mat d(coefficients);
  cv::projectPoints(rays, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), k, d, distorted);

  cv::Mat out(480, 640, CV_8UC1);
  const std::uint8_t* buffer = out.data;
  for (std::size_t i = 0; i < ideal.size(); ++i) {
    cv::Mat image(480, 640, CV_8UC1, cv::Scalar(0));
    cv::circle(image, cv::Point(cvRound(distorted[i].x * 16), cvRound(distorted[i].y * 16)), 3 * 16, cv::Scalar(255),
               cv::FILLED, cv::LINE_AA, 4);
    ASSERT_GT(cv::countNonZero(image), 0) << distorted[i];
    undistort.apply(image, out);
    ASSERT_EQ(out.data, buffer) << "apply() reallocated its output";
    const double shift = cv::norm(distorted[i] - ideal[i]);
    if (i < 4) {
      EXPECT_GT(shift, 10.0) << "point " << i << " is not moved enough by the lens to test anything";
    }
    const cv::Rect window(cvRound(ideal[i].x) - 12, cvRound(ideal[i].y) - 12, 25, 25);
    const cv::Moments m = cv::moments(out(window), false);
    ASSERT_GT(m.m00, 0.0) << "nothing near point " << i;
    EXPECT_NEAR(m.m00, cv::sum(out)[0], 1e-6 * m.m00) << "dot spread outside its window";
    const cv::Point2d centre(window.x + m.m10 / m.m00, window.y + m.m01 / m.m00);
    EXPECT_NEAR(centre.x, ideal[i].x, 0.6) << "point " << i;
    EXPECT_NEAR(centre.y, ideal[i].y, 0.6) << "point " << i;
  }
}

TEST(Undistorter, AlphaChoosesANewCameraMatrix) {
  core::Intrinsics in;
  in.fx = 300;
  in.fy = 300;
  in.cx = 320;
  in.cy = 240;
  in.distortion = {-0.3, 0.1, 0, 0, 0};
  const Undistorter all_pixels(in, 1.0);
  const Undistorter keep(in);
  EXPECT_LT(all_pixels.output().fx, keep.output().fx);  // barrel: keeping every source pixel zooms out
  EXPECT_THROW(Undistorter(core::Intrinsics{}), CalibrationError);
}

}  // namespace
}  // namespace linenav::camera
