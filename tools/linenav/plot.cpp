// SPDX-License-Identifier: MIT
// Charts for the linenav tool's reports; see plot.hpp.
#include "plot.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace linenav::tools::plot {

namespace {

const cv::Scalar kInk(40, 40, 40);
const cv::Scalar kGrid(225, 225, 225);
const cv::Scalar kZero(170, 170, 170);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

// A tick step of 1, 2 or 5 times a power of ten giving about `n` ticks over `span`.
double niceStep(double span, int n) {
  if (!(span > 0.0)) return 1.0;
  const double raw = span / n;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0}) {
    if (raw <= m * p) return m * p;
  }
  return 10.0 * p;
}

std::string tickText(double v, double step) {
  char buf[32];
  const int decimals = step >= 1.0 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  std::snprintf(buf, sizeof buf, "%.*f", decimals, std::abs(v) < step * 1e-6 ? 0.0 : v);
  return buf;
}

void text(cv::Mat& img, const std::string& s, cv::Point at, double scale, const cv::Scalar& bgr) {
  cv::putText(img, s, at, kFont, scale, bgr, 1, cv::LINE_AA);
}

}  // namespace

double pathLength(const std::vector<cv::Point2d>& xy) {
  double len = 0.0;
  const cv::Point2d* last = nullptr;
  for (const cv::Point2d& p : xy) {
    if (std::isnan(p.x) || std::isnan(p.y)) continue;
    if (last != nullptr) len += std::hypot(p.x - last->x, p.y - last->y);
    last = &p;
  }
  return len;
}

void drawTimePanels(cv::Mat& img, cv::Rect area, double t0, double t1, const std::vector<TimePanel>& panels) {
  if (panels.empty()) return;
  if (!(t1 > t0)) t1 = t0 + 1.0;
  const int left = 70;
  const int right = 150;  // legend
  const int bottom_axis = 34;
  const int gap = 14;
  const int n = static_cast<int>(panels.size());
  const int panel_h = (area.height - bottom_axis - gap * (n - 1)) / n;
  const int x0 = area.x + left;
  const int x1 = area.x + area.width - right;
  auto px = [&](double t) { return x0 + static_cast<int>(std::lround((t - t0) / (t1 - t0) * (x1 - x0))); };
  const double t_step = niceStep(t1 - t0, 10);
  for (int i = 0; i < n; ++i) {
    const TimePanel& p = panels[static_cast<std::size_t>(i)];
    const int y0 = area.y + i * (panel_h + gap);
    const int band_h = p.bands.empty() ? 0 : 10;
    const int ytop = y0 + 18;
    const int ybot = y0 + panel_h - band_h;
    // The y range over every series, NaN skipped, with a margin.
    double lo = std::numeric_limits<double>::infinity();
    double hi = -lo;
    for (const Series& s : p.series) {
      for (std::size_t k = 0; k < s.y.size() && k < s.x.size(); ++k) {
        if (std::isnan(s.y[k]) || s.x[k] < t0 || s.x[k] > t1) continue;
        lo = std::min(lo, s.y[k]);
        hi = std::max(hi, s.y[k]);
      }
    }
    if (!std::isfinite(lo)) {
      lo = 0.0;
      hi = 1.0;
    }
    if (p.zero_line) {
      lo = std::min(lo, 0.0);
      hi = std::max(hi, 0.0);
    }
    if (hi - lo < 1e-9) {
      hi += 0.5;
      lo -= 0.5;
    }
    const double margin = 0.06 * (hi - lo);
    lo -= margin;
    hi += margin;
    auto py = [&](double v) { return ybot - static_cast<int>(std::lround((v - lo) / (hi - lo) * (ybot - ytop))); };
    // Grid, y ticks, frame.
    const double y_step = niceStep(hi - lo, 4);
    for (double v = std::ceil(lo / y_step) * y_step; v <= hi; v += y_step) {
      cv::line(img, {x0, py(v)}, {x1, py(v)}, kGrid, 1);
      text(img, tickText(v, y_step), {area.x + 4, py(v) + 4}, 0.38, kInk);
    }
    for (double t = std::ceil(t0 / t_step) * t_step; t <= t1; t += t_step) {
      cv::line(img, {px(t), ytop}, {px(t), ybot}, kGrid, 1);
    }
    if (p.zero_line && lo < 0.0 && hi > 0.0) cv::line(img, {x0, py(0.0)}, {x1, py(0.0)}, kZero, 1);
    for (const Mark& m : p.marks) {
      if (m.x < t0 || m.x > t1) continue;
      cv::line(img, {px(m.x), ytop}, {px(m.x), ybot}, m.bgr, 1);
    }
    for (const Series& s : p.series) {
      std::vector<cv::Point> run;
      auto flush = [&] {
        if (run.size() >= 2) cv::polylines(img, run, false, s.bgr, s.thickness, cv::LINE_AA);
        if (run.size() == 1) cv::circle(img, run[0], 1, s.bgr, cv::FILLED);
        run.clear();
      };
      for (std::size_t k = 0; k < s.y.size() && k < s.x.size(); ++k) {
        if (std::isnan(s.y[k]) || s.x[k] < t0 || s.x[k] > t1) {
          flush();
          continue;
        }
        const cv::Point q(px(s.x[k]), py(s.y[k]));
        if (s.steps && !run.empty()) run.emplace_back(q.x, run.back().y);
        run.push_back(q);
      }
      flush();
    }
    if (band_h > 0) {
      for (const Band& b : p.bands) {
        const int a = px(std::max(b.x0, t0));
        const int e = std::max(a + 1, px(std::min(b.x1, t1)));
        cv::rectangle(img, cv::Rect(a, ybot + 1, e - a, band_h - 1), b.bgr, cv::FILLED);
      }
    }
    cv::rectangle(img, cv::Rect(x0, ytop, x1 - x0, ybot - ytop), kInk, 1);
    text(img, p.title, {x0, y0 + 13}, 0.45, kInk);
    int ly = ytop + 12;
    for (const Series& s : p.series) {
      if (s.label.empty()) continue;
      cv::line(img, {x1 + 10, ly - 4}, {x1 + 30, ly - 4}, s.bgr, 2);
      text(img, s.label, {x1 + 36, ly}, 0.4, kInk);
      ly += 16;
    }
  }
  const int axis_y = area.y + n * panel_h + (n - 1) * gap;
  for (double t = std::ceil(t0 / t_step) * t_step; t <= t1; t += t_step) {
    text(img, tickText(t, t_step), {px(t) - 10, axis_y + 16}, 0.38, kInk);
  }
  text(img, "time (s)", {x1 - 60, axis_y + 31}, 0.4, kInk);
}

void drawTopView(cv::Mat& img, cv::Rect area, const std::string& title, const std::vector<Path>& paths,
                 const std::vector<Point>& points) {
  double min_x = std::numeric_limits<double>::infinity();
  double min_y = min_x;
  double max_x = -min_x;
  double max_y = -min_x;
  auto grow = [&](const cv::Point2d& p) {
    if (std::isnan(p.x) || std::isnan(p.y)) return;
    min_x = std::min(min_x, p.x);
    max_x = std::max(max_x, p.x);
    min_y = std::min(min_y, p.y);
    max_y = std::max(max_y, p.y);
  };
  for (const Path& p : paths) std::for_each(p.xy.begin(), p.xy.end(), grow);
  for (const Point& p : points) grow(p.xy);
  const cv::Rect inner(area.x + 10, area.y + 26, area.width - 20,
                       area.height - 36 - 16 * static_cast<int>(paths.size()));
  cv::rectangle(img, inner, kInk, 1);
  text(img, title, {area.x + 10, area.y + 16}, 0.45, kInk);
  if (!std::isfinite(min_x)) {
    text(img, "no poses", {inner.x + 10, inner.y + 20}, 0.45, kInk);
    return;
  }
  const double margin = 0.5;
  min_x -= margin;
  max_x += margin;
  min_y -= margin;
  max_y += margin;
  const double scale = std::min(inner.width / (max_x - min_x), inner.height / (max_y - min_y));
  const double cx = 0.5 * (min_x + max_x);
  const double cy = 0.5 * (min_y + max_y);
  auto px = [&](const cv::Point2d& p) {
    return cv::Point(inner.x + inner.width / 2 + static_cast<int>(std::lround((p.x - cx) * scale)),
                     inner.y + inner.height / 2 - static_cast<int>(std::lround((p.y - cy) * scale)));
  };
  // A grid of 1 m (or coarser on a large map) with the lines labelled.
  const double step = std::max(1.0, niceStep(std::max(max_x - min_x, max_y - min_y), 12));
  for (double x = std::ceil(min_x / step) * step; x <= max_x; x += step) {
    const cv::Point a = px({x, min_y});
    const cv::Point b = px({x, max_y});
    cv::line(img, {a.x, std::min(a.y, inner.y + inner.height - 1)}, {b.x, std::max(b.y, inner.y + 1)}, kGrid, 1);
  }
  for (double y = std::ceil(min_y / step) * step; y <= max_y; y += step) {
    const cv::Point a = px({min_x, y});
    const cv::Point b = px({max_x, y});
    cv::line(img, {std::max(a.x, inner.x + 1), a.y}, {std::min(b.x, inner.x + inner.width - 1), b.y}, kGrid, 1);
  }
  for (const Path& p : paths) {
    std::vector<cv::Point> run;
    for (const cv::Point2d& q : p.xy) {
      if (std::isnan(q.x) || std::isnan(q.y)) {
        if (run.size() >= 2) cv::polylines(img, run, false, p.bgr, p.thickness, cv::LINE_AA);
        run.clear();
        continue;
      }
      run.push_back(px(q));
    }
    if (run.size() >= 2) cv::polylines(img, run, false, p.bgr, p.thickness, cv::LINE_AA);
    const auto first = std::find_if(p.xy.begin(), p.xy.end(), [](const cv::Point2d& q) { return !std::isnan(q.x); });
    if (first != p.xy.end()) cv::circle(img, px(*first), 5, p.bgr, 2, cv::LINE_AA);  // where it starts
  }
  for (const Point& p : points) {
    cv::circle(img, px(p.xy), 4, p.bgr, cv::FILLED, cv::LINE_AA);
    if (!p.label.empty()) text(img, p.label, px(p.xy) + cv::Point(5, -5), 0.35, p.bgr);
  }
  int ly = inner.y + inner.height + 16;
  for (const Path& p : paths) {
    cv::line(img, {inner.x, ly - 4}, {inner.x + 20, ly - 4}, p.bgr, 2);
    char buf[160];
    std::snprintf(buf, sizeof buf, "%s (%.1f m)", p.label.c_str(), pathLength(p.xy));
    text(img, buf, {inner.x + 26, ly}, 0.4, kInk);
    ly += 16;
  }
  char grid[48];
  std::snprintf(grid, sizeof grid, "grid %.0f m", step);
  text(img, grid, {inner.x + inner.width - 70, inner.y + inner.height + 16}, 0.4, kInk);
}

}  // namespace linenav::tools::plot
