// SPDX-License-Identifier: MIT
// Top view of a simulated world as a colour image, with paths drawn over it: what
// `linenav sim plot` writes and what the demo uses for its taught / repeated path plot.
//
// Guarantees: a fixed scale (pixels per metre) with +x to the right and +y up; toPixel()
// maps world metres to image pixels so callers can add their own marks.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "linenav/core/types.hpp"
#include "linenav/drivers/sim/world.hpp"

namespace linenav::sim {

class TopView {
 public:
  explicit TopView(const Scene& scene, double px_per_m = 40.0, double margin_m = 0.5);

  [[nodiscard]] cv::Point2f toPixel(double x, double y) const;
  void drawPath(const std::vector<core::Pose2>& poses, const cv::Scalar& bgr, int thickness = 2);
  void drawPose(const core::Pose2& pose, const cv::Scalar& bgr);
  void label(const std::string& text, int line, const cv::Scalar& bgr);
  [[nodiscard]] const cv::Mat& image() const noexcept { return image_; }

 private:
  double scale_;
  double min_x_;
  double max_y_;
  cv::Mat image_;
};

}  // namespace linenav::sim
