// SPDX-License-Identifier: MIT
// Small charts for the linenav tool's PNG reports (`run show`, `map show`): time-series
// panels that share one time axis, and a top view of paths at equal x and y scales.
// Drawn with OpenCV only; NaN values are gaps, not zeros.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace linenav::tools::plot {

struct Series {
  std::vector<double> x;
  std::vector<double> y;
  cv::Scalar bgr;
  std::string label;
  bool steps = false;  // hold each value until the next x (indices, states)
  int thickness = 1;
};

// A vertical line across a panel at time x (a key switch, a latch).
struct Mark {
  double x = 0.0;
  cv::Scalar bgr;
};

// A coloured band segment along the time axis (e.g. the navigator's state).
struct Band {
  double x0 = 0.0;
  double x1 = 0.0;
  cv::Scalar bgr;
};

struct TimePanel {
  std::string title;
  std::vector<Series> series;
  std::vector<Mark> marks;
  std::vector<Band> bands;  // drawn as a strip along the bottom of the panel
  bool zero_line = true;
};

// Draws `panels` stacked in `area` over the time range [t0, t1]; the last one carries the
// time axis labels.
void drawTimePanels(cv::Mat& image, cv::Rect area, double t0, double t1, const std::vector<TimePanel>& panels);

struct Path {
  std::vector<cv::Point2d> xy;  // metres
  cv::Scalar bgr;
  std::string label;
  int thickness = 2;
};
struct Point {
  cv::Point2d xy;
  std::string label;
  cv::Scalar bgr;
};

// A top view (x right, y up, 1 m grid) of paths and labelled points, fitted into `area`.
void drawTopView(cv::Mat& image, cv::Rect area, const std::string& title, const std::vector<Path>& paths,
                 const std::vector<Point>& points);

// The length of a path in metres (NaN points skipped).
[[nodiscard]] double pathLength(const std::vector<cv::Point2d>& xy);

}  // namespace linenav::tools::plot
