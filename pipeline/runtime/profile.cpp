// SPDX-License-Identifier: MIT
// Deadline profile formatting; see profile.hpp.
#include "linenav/pipeline/runtime/profile.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace linenav::pipeline {

namespace {

nlohmann::json percentilesJson(const Percentiles& p) {
  return {{"p50_s", p.p50_s},   {"p90_s", p.p90_s}, {"p99_s", p.p99_s},
          {"p999_s", p.p999_s}, {"max_s", p.max_s}, {"count", p.count}};
}

std::string ms(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%8.2f", s * 1e3);
  return buf;
}

std::string row(const LatencyProfile& l) {
  char buf[200];
  std::snprintf(buf, sizeof buf, "  %-22s %s %s %s %s %s  %7llu\n", l.name.c_str(), ms(l.p.p50_s).c_str(),
                ms(l.p.p90_s).c_str(), ms(l.p.p99_s).c_str(), ms(l.p.p999_s).c_str(), ms(l.p.max_s).c_str(),
                static_cast<unsigned long long>(l.p.count));
  return buf;
}

}  // namespace

Percentiles percentilesOf(const core::LatencyHistogram& h) {
  return Percentiles{h.quantile(0.5), h.quantile(0.9), h.quantile(0.99), h.quantile(0.999), h.max(), h.count()};
}

LatencyProfile latencyProfile(std::string name, std::string what, const core::LatencyHistogram& h) {
  LatencyProfile l{std::move(name), std::move(what), percentilesOf(h), {}};
  l.buckets.resize(core::LatencyHistogram::kBuckets);
  for (int i = 0; i < core::LatencyHistogram::kBuckets; ++i) l.buckets[static_cast<std::size_t>(i)] = h.bucketCount(i);
  return l;
}

// The report's plain fields, each under its own name; the latency profiles, the capture
// interval and the live view's figures (only when it ran) are added by toJson.
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(ProfileReport, source, requested_s, measured_s, navigating_s, end_state, fps,
                                   deadline_s, command_period_s, link_timeout_s, frames, commands_sent, deadline_misses,
                                   longest_miss_run, drops, skipped, wire_measured, wire_unpaired, wire_deadline_misses,
                                   realtime_granted, realtime_note, memory_locked, stress_threads, render_mean_s,
                                   render_max_s, render_cpu_mean_s, latches, latch_reasons, load_average, view)

nlohmann::json toJson(const ProfileReport& r) {
  nlohmann::json j = r;
  // The camera-to-wire figures at the top level (end_to_end_p50_s ... end_to_end_count).
  // Held in a local: items() refers to its json, and a temporary would be gone before the loop.
  const nlohmann::json end_to_end = percentilesJson(r.end_to_end.p);
  for (const auto& [key, value] : end_to_end.items()) j["end_to_end_" + key] = value;
  j["end_to_end_ends"] = r.end_to_end.what;
  j["end_to_end_pipeline"] = percentilesJson(r.end_to_end_pipeline.p);
  nlohmann::json stages = nlohmann::json::object();
  for (const LatencyProfile& s : r.stages) {
    nlohmann::json st = percentilesJson(s.p);
    st["what"] = s.what;
    stages[s.name] = st;
  }
  j["stages"] = stages;
  j["period"] = percentilesJson(r.period.p);
  j["period"]["nominal_s"] = r.fps > 0.0 ? 1.0 / r.fps : 0.0;
  const ProfileReport::Interval& ci = r.capture_interval;
  j["capture_interval"] = {{"mean_s", ci.mean_s}, {"stddev_s", ci.stddev_s},         {"min_s", ci.min_s},
                           {"max_s", ci.max_s},   {"max_jitter_s", ci.max_jitter_s}, {"count", ci.count}};
  if (r.view) {
    j["view_frames_received"] = r.view_frames_received;
    j["view_fps"] = r.view_fps;
    j["view_frames_published"] = r.view_frames_published;
    j["view_frames_dropped"] = r.view_frames_dropped;
    j["view_draw_ms_max"] = r.view_draw_ms_max;
  }
  return j;
}

std::string toText(const ProfileReport& r) {
  std::string out;
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "linenav profile: %s, %.1f s measured of %.1f s asked (navigating %.1f s, end state %s)\n",
                r.source.c_str(), r.measured_s, r.requested_s, r.navigating_s, r.end_state.c_str());
  out += buf;
  std::snprintf(buf, sizeof buf,
                "  camera %.1f fps, deadline %.1f ms, robot command period %.0f ms, link timeout %.0f ms, load "
                "average %s\n",
                r.fps, r.deadline_s * 1e3, r.command_period_s * 1e3, r.link_timeout_s * 1e3, r.load_average.c_str());
  out += buf;
  std::snprintf(buf, sizeof buf, "  real-time priority: %s%s%s; memory locked: %s; stress threads: %d\n",
                r.realtime_granted ? "granted" : "refused", r.realtime_note.empty() ? "" : " (",
                r.realtime_note.empty() ? "" : (r.realtime_note + ")").c_str(), r.memory_locked ? "yes" : "no",
                r.stress_threads);
  out += buf;
  if (r.render_mean_s > 0.0) {
    std::snprintf(buf, sizeof buf,
                  "  simulated camera rendering alone: %.2f ms CPU per frame (wall mean %.2f ms, max %.2f ms); at %.0f "
                  "fps it takes %.0f%% of one core\n",
                  r.render_cpu_mean_s * 1e3, r.render_mean_s * 1e3, r.render_max_s * 1e3, r.fps,
                  100.0 * r.render_cpu_mean_s * r.fps);
    out += buf;
  }
  std::snprintf(buf, sizeof buf,
                "  frames %llu, commands sent %llu, deadline misses %llu (longest run %d), drops %llu, skipped %llu\n",
                static_cast<unsigned long long>(r.frames), static_cast<unsigned long long>(r.commands_sent),
                static_cast<unsigned long long>(r.deadline_misses), r.longest_miss_run,
                static_cast<unsigned long long>(r.drops), static_cast<unsigned long long>(r.skipped));
  out += buf;
  if (r.wire_measured) {
    std::snprintf(buf, sizeof buf,
                  "  on the wire: %llu command(s) written after their deadline, %llu superseded before written\n",
                  static_cast<unsigned long long>(r.wire_deadline_misses),
                  static_cast<unsigned long long>(r.wire_unpaired));
    out += buf;
  }
  if (r.view) {
    std::snprintf(buf, sizeof buf,
                  "  live view attached: one viewer received %llu frames (%.1f frames/s); the match stage published "
                  "%llu, the server dropped %llu for the viewer; drawing + JPEG max %.1f ms\n",
                  static_cast<unsigned long long>(r.view_frames_received), r.view_fps,
                  static_cast<unsigned long long>(r.view_frames_published),
                  static_cast<unsigned long long>(r.view_frames_dropped), r.view_draw_ms_max);
    out += buf;
  }
  if (r.latches > 0) {
    std::snprintf(buf, sizeof buf, "  emergency stops latched and released: %d (%s)\n", r.latches,
                  r.latch_reasons.c_str());
    out += buf;
  }
  out += "  latency, ms               p50      p90      p99    p99.9      max    count\n";
  for (const LatencyProfile& s : r.stages) out += row(s);
  out += row(r.end_to_end);
  if (r.wire_measured) out += row(r.end_to_end_pipeline);
  out += row(r.period);
  if (r.capture_interval.count > 0) {
    const ProfileReport::Interval& ci = r.capture_interval;
    std::snprintf(buf, sizeof buf,
                  "  capture interval (exact): mean %.3f ms, stddev %.3f ms, min %.3f ms, max %.3f ms, max jitter %.3f "
                  "ms over %llu intervals\n",
                  ci.mean_s * 1e3, ci.stddev_s * 1e3, ci.min_s * 1e3, ci.max_s * 1e3, ci.max_jitter_s * 1e3,
                  static_cast<unsigned long long>(ci.count));
    out += buf;
  }
  out += "  where each is measured:\n";
  for (const LatencyProfile& s : r.stages) out += "    " + s.name + ": " + s.what + "\n";
  out += "    " + r.end_to_end.name + ": " + r.end_to_end.what + "\n";
  if (r.wire_measured) out += "    " + r.end_to_end_pipeline.name + ": " + r.end_to_end_pipeline.what + "\n";
  out += "    " + r.period.name + ": " + r.period.what + "\n";
  return out;
}

void writeHistogramPng(const ProfileReport& r, const std::string& path) {
  std::vector<const LatencyProfile*> panels;
  for (const LatencyProfile& s : r.stages) panels.push_back(&s);
  panels.push_back(&r.end_to_end);
  if (r.wire_measured) panels.push_back(&r.end_to_end_pipeline);

  constexpr int kWidth = 960;
  constexpr int kLeft = 70;
  constexpr int kRight = 30;
  constexpr int kPanel = 120;
  constexpr int kTop = 40;
  constexpr int kBottom = 40;
  constexpr double kLogMin = -5.0;  // 10 us
  constexpr double kLogMax = 0.0;   // 1 s
  const int height = kTop + kPanel * static_cast<int>(panels.size()) + kBottom;
  cv::Mat img(height, kWidth, CV_8UC3, cv::Scalar(255, 255, 255));
  const double plot_w = kWidth - kLeft - kRight;
  auto xOf = [&](double seconds) {
    const double lx = std::clamp(std::log10(std::max(seconds, 1e-12)), kLogMin, kLogMax);
    return kLeft + static_cast<int>(std::lround((lx - kLogMin) / (kLogMax - kLogMin) * plot_w));
  };
  const cv::Scalar black(0, 0, 0);
  const cv::Scalar grey(200, 200, 200);
  const cv::Scalar bar(180, 120, 40);
  const cv::Scalar red(0, 0, 220);
  const cv::Scalar blue(200, 60, 0);
  char title[200];
  std::snprintf(title, sizeof title, "%s: %.0f s, %llu frames, %llu misses; latency histograms (log scale)",
                r.source.c_str(), r.measured_s, static_cast<unsigned long long>(r.frames),
                static_cast<unsigned long long>(r.deadline_misses));
  cv::putText(img, title, {10, 25}, cv::FONT_HERSHEY_SIMPLEX, 0.55, black, 1, cv::LINE_AA);

  for (std::size_t k = 0; k < panels.size(); ++k) {
    const LatencyProfile& l = *panels[k];
    const int top = kTop + kPanel * static_cast<int>(k) + 18;
    const int bottom = kTop + kPanel * static_cast<int>(k + 1) - 6;
    for (int d = static_cast<int>(kLogMin); d <= static_cast<int>(kLogMax); ++d) {
      const int x = xOf(std::pow(10.0, d));
      cv::line(img, {x, top}, {x, bottom}, grey, 1);
    }
    cv::line(img, {kLeft, bottom}, {kWidth - kRight, bottom}, black, 1);
    std::uint64_t peak = 0;
    for (std::uint64_t c : l.buckets) peak = std::max(peak, c);
    for (std::size_t i = 1; i + 1 < l.buckets.size() && peak > 0; ++i) {
      if (l.buckets[i] == 0) continue;
      const double hi = core::LatencyHistogram::bucketUpperEdge(static_cast<int>(i));
      const double lo = core::LatencyHistogram::bucketUpperEdge(static_cast<int>(i) - 1);
      const int x0 = xOf(lo);
      const int x1 = std::max(xOf(hi), x0 + 1);
      const int h = std::max(1, static_cast<int>(std::lround(static_cast<double>(l.buckets[i]) /
                                                             static_cast<double>(peak) * (bottom - top))));
      cv::rectangle(img, cv::Point(x0, bottom - h), cv::Point(x1 - 1, bottom), bar, cv::FILLED);
    }
    if (l.p.count > 0) {
      const int xp = xOf(l.p.p99_s);
      cv::line(img, {xp, top}, {xp, bottom}, blue, 1);
    }
    const int xd = xOf(r.deadline_s);
    cv::line(img, {xd, top - 4}, {xd, bottom}, red, 2);
    char label[200];
    std::snprintf(label, sizeof label, "%s  p50 %.2f  p99 %.2f  max %.2f ms  (n %llu)", l.name.c_str(), l.p.p50_s * 1e3,
                  l.p.p99_s * 1e3, l.p.max_s * 1e3, static_cast<unsigned long long>(l.p.count));
    cv::putText(img, label, {kLeft + 4, top + 2}, cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1, cv::LINE_AA);
  }
  const char* ticks[] = {"10 us", "100 us", "1 ms", "10 ms", "100 ms", "1 s"};
  for (int d = static_cast<int>(kLogMin); d <= static_cast<int>(kLogMax); ++d) {
    const int x = xOf(std::pow(10.0, d));
    cv::putText(img, ticks[d - static_cast<int>(kLogMin)], {x - 18, height - kBottom + 18}, cv::FONT_HERSHEY_SIMPLEX,
                0.4, black, 1, cv::LINE_AA);
  }
  char legend[120];
  std::snprintf(legend, sizeof legend, "red: deadline %.0f ms   blue: p99", r.deadline_s * 1e3);
  cv::putText(img, legend, {kLeft, height - 6}, cv::FONT_HERSHEY_SIMPLEX, 0.4, red, 1, cv::LINE_AA);
  bool written = false;
  try {
    written = cv::imwrite(path, img);
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": cannot write the histogram PNG: " + e.what());
  }
  if (!written) throw std::runtime_error(path + ": cannot write the histogram PNG");
}

}  // namespace linenav::pipeline
