// SPDX-License-Identifier: MIT
// `camera calibrate` end to end on synthetic views: chessboard images rendered with a known
// camera (pinhole + radial-tangential lens), written as PNG files, found, calibrated,
// written and read back; the recovered camera must be the one that rendered them.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "linenav/drivers/camera/calibration.hpp"
#include "linenav/drivers/camera/chessboard_calibration.hpp"
#include "linenav/drivers/camera/image_import.hpp"

namespace linenav::camera {
namespace {

namespace fs = std::filesystem;

// Renders board views seen through the camera (K, D). Per pixel, the inverse mapping: each
// of ss x ss sub-pixel samples is undistorted once (the same for every view), then carried
// to the board plane by the view's inverse homography and shaded by the square it lands
// in; the samples' mean anti-aliases the edges, as a sensor integrates over a pixel.
class BoardRenderer {
 public:
  BoardRenderer(const core::Intrinsics& cam, const BoardSpec& board, int ss) : cam_(cam), board_(board), ss_(ss) {
    std::vector<cv::Point2f> samples;
    samples.reserve(static_cast<std::size_t>(cam.width * cam.height * ss * ss));
    for (int y = 0; y < cam.height; ++y) {
      for (int x = 0; x < cam.width; ++x) {
        for (int j = 0; j < ss; ++j) {
          for (int i = 0; i < ss; ++i) {
            samples.emplace_back(static_cast<float>(x - 0.5 + (i + 0.5) / ss),
                                 static_cast<float>(y - 0.5 + (j + 0.5) / ss));
          }
        }
      }
    }
    const cv::Mat k(cameraMatrix(cam));
    const cv::Mat d(std::vector<double>(cam.distortion.begin(), cam.distortion.end()), true);
    cv::undistortPoints(samples, pinhole_, k, d, cv::noArray(), k, cv::TermCriteria(cv::TermCriteria::COUNT, 12, 0.0));
  }

  // The board (its first inner corner at the origin, rows along x) at rotation `rvec` and
  // translation `t` in the camera frame.
  cv::Mat render(const cv::Vec3d& rvec, const cv::Vec3d& t, cv::RNG& rng) const {
    cv::Matx33d r;
    cv::Rodrigues(rvec, r);
    const cv::Matx33d h =
        cameraMatrix(cam_) * cv::Matx33d(r(0, 0), r(0, 1), t[0], r(1, 0), r(1, 1), t[1], r(2, 0), r(2, 1), t[2]);
    const cv::Matx33d hinv = h.inv();
    const double s = board_.square_m;
    cv::Mat img(cam_.height, cam_.width, CV_8UC1);
    const int n = ss_ * ss_;
    std::size_t k = 0;
    for (int y = 0; y < cam_.height; ++y) {
      auto* row = img.ptr<std::uint8_t>(y);
      for (int x = 0; x < cam_.width; ++x) {
        double sum = 0.0;
        for (int q = 0; q < n; ++q, ++k) {
          const cv::Point2f& p = pinhole_[k];
          const cv::Vec3d b = hinv * cv::Vec3d(p.x, p.y, 1.0);
          sum += shade(b[0] / b[2], b[1] / b[2], s);
        }
        row[x] = cv::saturate_cast<std::uint8_t>(sum / n + rng.gaussian(1.5));
      }
    }
    return img;
  }

 private:
  // Black and white squares, one white square's width of white margin, grey beyond.
  double shade(double X, double Y, double s) const {
    const double x0 = -s;
    const double y0 = -s;
    const double x1 = board_.cols * s;
    const double y1 = board_.rows * s;
    if (X < x0 - s || X > x1 + s || Y < y0 - s || Y > y1 + s) return 120.0;
    if (X < x0 || X > x1 || Y < y0 || Y > y1) return 235.0;
    const auto ix = static_cast<long>(std::floor((X - x0) / s));
    const auto iy = static_cast<long>(std::floor((Y - y0) / s));
    return (ix + iy) % 2 == 0 ? 25.0 : 235.0;
  }

  core::Intrinsics cam_;
  BoardSpec board_;
  int ss_;
  std::vector<cv::Point2f> pinhole_;
};

TEST(BoardCalibration, RecoversTheCameraThatRenderedTheViews) {
  core::Intrinsics truth;
  truth.width = 640;
  truth.height = 480;
  truth.fx = 470.0;
  truth.fy = 466.0;
  truth.cx = 324.5;
  truth.cy = 236.0;
  truth.distortion = {-0.27, 0.085, 0.0007, -0.0004, 0.0};
  const BoardSpec board = parseBoard("chessboard:9x6:0.025");
  const BoardRenderer renderer(truth, board, 2);  // 2x2 samples a pixel: 0.7 s of CPU for 14 views

  const fs::path dir = fs::temp_directory_path() / ("linenav-board-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  // Views over the whole image (the corners constrain the lens), tilted both ways.
  cv::RNG rng(20240611);
  const double w = (board.cols - 1) * board.square_m;
  const double h = (board.rows - 1) * board.square_m;
  const std::vector<cv::Point3d> board_outline = {{-2 * board.square_m, -2 * board.square_m, 0},
                                                  {w + 2 * board.square_m, -2 * board.square_m, 0},
                                                  {w + 2 * board.square_m, h + 2 * board.square_m, 0},
                                                  {-2 * board.square_m, h + 2 * board.square_m, 0}};
  const cv::Mat k(cameraMatrix(truth));
  const cv::Mat d(std::vector<double>(truth.distortion.begin(), truth.distortion.end()), true);
  int written = 0;
  for (int attempt = 0; written < 14 && attempt < 2000; ++attempt) {
    const cv::Point2d target(rng.uniform(0.12, 0.88) * truth.width, rng.uniform(0.12, 0.88) * truth.height);
    const cv::Vec3d rvec(rng.uniform(-0.55, 0.55), rng.uniform(-0.55, 0.55), rng.uniform(-0.35, 0.35));
    const double z = rng.uniform(0.32, 0.55);
    cv::Matx33d r;
    cv::Rodrigues(rvec, r);
    const cv::Vec3d centre = r * cv::Vec3d(w / 2, h / 2, 0);
    const cv::Vec3d t = z * cv::Vec3d((target.x - truth.cx) / truth.fx, (target.y - truth.cy) / truth.fy, 1.0) - centre;
    std::vector<cv::Point2d> outline;
    cv::projectPoints(board_outline, rvec, t, k, d, outline);
    bool inside = true;
    for (const cv::Point2d& p : outline)
      inside = inside && p.x > 4 && p.y > 4 && p.x < truth.width - 5 && p.y < truth.height - 5;
    if (!inside) continue;
    const cv::Mat img = renderer.render(rvec, t, rng);
    ASSERT_TRUE(cv::imwrite((dir / ("view" + std::to_string(written) + ".png")).string(), img));
    ++written;
  }
  ASSERT_EQ(written, 14) << "could not place the views";

  // What `linenav camera calibrate --images DIR` does.
  std::vector<std::vector<cv::Point2f>> views;
  cv::Size size;
  for (const fs::path& f : listImages(dir)) {
    const cv::Mat gray = cv::imread(f.string(), cv::IMREAD_GRAYSCALE);
    size = gray.size();
    std::vector<cv::Point2f> corners = findBoard(gray, board);
    EXPECT_EQ(corners.size(), 54U) << f << ": board not found";
    if (!corners.empty()) views.push_back(std::move(corners));
  }
  CalibrationOptions options;
  const CalibrationResult result = calibrate(views, size, board, options);
  const core::Intrinsics& got = result.intrinsics;
  std::printf("recovered fx %.3f fy %.3f cx %.3f cy %.3f k1 %.5f k2 %.5f p1 %.6f p2 %.6f k3 %.5f, RMS %.3f px\n",
              got.fx, got.fy, got.cx, got.cy, got.distortion[0], got.distortion[1], got.distortion[2],
              got.distortion[3], got.distortion[4], result.rms_px);
  EXPECT_NEAR(got.fx, truth.fx, 0.01 * truth.fx);
  EXPECT_NEAR(got.fy, truth.fy, 0.01 * truth.fy);
  EXPECT_NEAR(got.cx, truth.cx, 0.01 * truth.cx);
  EXPECT_NEAR(got.cy, truth.cy, 0.01 * truth.cy);
  EXPECT_NEAR(got.distortion[0], truth.distortion[0], 0.01);
  EXPECT_LT(result.rms_px, 0.5);
  EXPECT_NO_THROW(acceptCalibration(result, options));

  // Written and read back by the reader the cameras and import use.
  CalibrationReport report;
  report.rms_px = result.rms_px;
  report.views = static_cast<int>(views.size());
  report.board = board.text();
  report.source = "images:" + dir.string();
  writeCalibration((dir / "calib.yaml").string(), got, report);
  const CalibrationFile back = readCalibration((dir / "calib.yaml").string());
  EXPECT_DOUBLE_EQ(back.intrinsics.fx, got.fx);
  EXPECT_EQ(back.intrinsics.distortion, got.distortion);

  // A limit the result does not meet refuses it with both figures.
  CalibrationOptions strict;
  strict.max_rms_px = result.rms_px / 2;
  try {
    acceptCalibration(result, strict);
    ADD_FAILURE() << "an RMS above the limit was accepted";
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("is above the limit"), std::string::npos) << e.what();
  }
  // Too few views are refused before calibrating.
  CalibrationOptions many;
  many.min_views = 20;
  EXPECT_THROW((void)calibrate(views, size, board, many), CalibrationError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace linenav::camera
