// SPDX-License-Identifier: MIT
// TopView: floors, walls, doors, posters, lights, furniture and the centre line.
#include "linenav/drivers/sim/plot.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace linenav::sim {

TopView::TopView(const Scene& scene, double px_per_m, double margin_m) : scale_(px_per_m) {
  double min_x = 1e9, max_x = -1e9, min_y = 1e9, max_y = -1e9;
  for (const Segment2& s : scene.obstacles) {
    for (const Eigen::Vector2d& p : {s.a, s.b}) {
      min_x = std::min(min_x, p.x());
      max_x = std::max(max_x, p.x());
      min_y = std::min(min_y, p.y());
      max_y = std::max(max_y, p.y());
    }
  }
  for (const Eigen::Vector2d& p : scene.path.waypoints()) {
    min_x = std::min(min_x, p.x());
    max_x = std::max(max_x, p.x());
    min_y = std::min(min_y, p.y());
    max_y = std::max(max_y, p.y());
  }
  if (min_x > max_x) min_x = max_x = min_y = max_y = 0.0;
  min_x_ = min_x - margin_m;
  max_y_ = max_y + margin_m;
  const int w = std::max(720, static_cast<int>(std::ceil((max_x - min_x + 2 * margin_m) * scale_)));
  const int h = static_cast<int>(std::ceil((max_y - min_y + 2 * margin_m) * scale_)) + 60;
  image_ = cv::Mat(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  auto corners = [&](const Patch& p) {
    std::vector<cv::Point> pts;
    for (const Eigen::Vector3d& c : {p.origin, p.point(p.width, 0), p.point(p.width, p.height), p.point(0, p.height)}) {
      pts.push_back(toPixel(c.x(), c.y()));
    }
    return pts;
  };
  for (const Patch& p : scene.patches) {
    if (p.tag == "floor") cv::fillConvexPoly(image_, corners(p), cv::Scalar(225, 225, 225), cv::LINE_AA);
  }
  for (const Patch& p : scene.patches) {
    if (p.tag.rfind("light:", 0) == 0) cv::fillConvexPoly(image_, corners(p), cv::Scalar(150, 235, 250), cv::LINE_AA);
  }
  for (const Segment2& s : scene.obstacles) {
    const bool wall = s.what.rfind("wall", 0) == 0;
    cv::line(image_, toPixel(s.a.x(), s.a.y()), toPixel(s.b.x(), s.b.y()),
             wall ? cv::Scalar(30, 30, 30) : cv::Scalar(60, 100, 160), wall ? 3 : 2, cv::LINE_AA);
  }
  for (const Patch& p : scene.patches) {
    const bool door = p.tag == "door" || p.tag == "door_open";
    if (!door && p.tag != "poster") continue;
    const Eigen::Vector3d a = p.origin;
    const Eigen::Vector3d b = p.point(p.width, 0);
    const cv::Scalar colour = p.tag == "door" ? cv::Scalar(40, 80, 140)
                              : p.tag == "door_open" ? cv::Scalar(60, 200, 60)
                                                     : cv::Scalar(200, 80, 200);
    cv::line(image_, toPixel(a.x(), a.y()), toPixel(b.x(), b.y()), colour, door ? 5 : 4, cv::LINE_AA);
  }
  std::vector<core::Pose2> centre;
  for (const Eigen::Vector2d& p : scene.path.waypoints()) centre.push_back({p.x(), p.y(), 0.0});
  drawPath(centre, cv::Scalar(200, 120, 0), 1);
  for (const Eigen::Vector2d& p : scene.path.waypoints()) cv::circle(image_, toPixel(p.x(), p.y()), 3, cv::Scalar(200, 120, 0), -1);
  label(scene.name + "  (1 m = " + std::to_string(static_cast<int>(scale_)) + " px; blue: centre line, brown: doors, "
        "green: open doors, magenta: posters)", 0, cv::Scalar(0, 0, 0));
}

cv::Point2f TopView::toPixel(double x, double y) const {
  return {static_cast<float>((x - min_x_) * scale_), static_cast<float>((max_y_ - y) * scale_)};
}

void TopView::drawPath(const std::vector<core::Pose2>& poses, const cv::Scalar& bgr, int thickness) {
  for (std::size_t i = 1; i < poses.size(); ++i) {
    cv::line(image_, toPixel(poses[i - 1].x, poses[i - 1].y), toPixel(poses[i].x, poses[i].y), bgr, thickness, cv::LINE_AA);
  }
}

void TopView::drawPose(const core::Pose2& pose, const cv::Scalar& bgr) {
  const cv::Point2f c = toPixel(pose.x, pose.y);
  const cv::Point2f tip = toPixel(pose.x + 0.4 * std::cos(pose.theta), pose.y + 0.4 * std::sin(pose.theta));
  cv::circle(image_, c, static_cast<int>(0.26 * scale_), bgr, 1, cv::LINE_AA);
  cv::arrowedLine(image_, c, tip, bgr, 2, cv::LINE_AA);
}

void TopView::label(const std::string& text, int line, const cv::Scalar& bgr) {
  cv::putText(image_, text, cv::Point(8, image_.rows - 40 + 18 * line), cv::FONT_HERSHEY_SIMPLEX, 0.45, bgr, 1, cv::LINE_AA);
}

}  // namespace linenav::sim
