// SPDX-License-Identifier: MIT
// The live view: the frame the pipeline hands over, the overlay, the view thread; see
// live_view.hpp.
#include "linenav/pipeline/runtime/live_view.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>

#include "linenav/core/thread.hpp"
#include "linenav/pipeline/map/map_store.hpp"

namespace linenav::pipeline {

namespace {

using namespace std::chrono_literals;

const cv::Scalar kAll(0, 140, 255);    // orange: every segment of the frame
const cv::Scalar kN(60, 220, 60);      // green: matched with I_N
const cv::Scalar kNN(255, 150, 40);    // blue: matched with I_NN
const cv::Scalar kBoth(255, 60, 255);  // magenta: with both (three-view)
const cv::Scalar kKey(150, 150, 150);  // a key image's unmatched segments
const cv::Scalar kText(255, 255, 255);
const cv::Scalar kBand(0, 0, 0);

// Placeholder frames while nothing is published, and how long "nothing" is.
constexpr auto kPlaceholderAfter = 1s;

template <typename Out, typename In, typename F>
int copyCapped(std::vector<Out>& out, const In& in, F convert) {
  out.clear();
  int left = 0;
  for (const auto& x : in) {
    if (out.size() >= kMaxViewLines) {
      ++left;
      continue;
    }
    out.push_back(convert(x));
  }
  return left;
}

ViewSegment toView(const features::Segment& s) {
  return {s.a.x, s.a.y, s.b.x, s.b.y};
}

void line(cv::Mat& img, const ViewSegment& s, cv::Point2f offset, float scale, const cv::Scalar& colour, int width) {
  cv::line(img, cv::Point2f(s.ax, s.ay) * scale + offset, cv::Point2f(s.bx, s.by) * scale + offset, colour, width,
           cv::LINE_AA);
}

cv::Point2f midpoint(const ViewSegment& s) {
  return {0.5F * (s.ax + s.bx), 0.5F * (s.ay + s.by)};
}

void text(cv::Mat& img, const std::string& t, cv::Point at, double scale = 0.5) {
  cv::putText(img, t, at, cv::FONT_HERSHEY_SIMPLEX, scale, kText, 1, cv::LINE_AA);
}

// A key image's panel: the image scaled into it (when given), its segments over it, the
// matched ones in `colour`.
void drawKey(cv::Mat& canvas, cv::Rect panel, float scale, const std::shared_ptr<const cv::Mat>& image,
             const std::vector<ViewSegment>& key, const std::vector<char>& matched, const cv::Scalar& colour,
             const std::string& title) {
  cv::Mat roi = canvas(panel);
  roi.setTo(cv::Scalar(30, 30, 30));
  if (image != nullptr && !image->empty()) {
    // The key image's size is the camera's (checked by the map's intrinsics); scaled like
    // its segments, cut to the panel.
    cv::Mat scaled;
    cv::resize(*image, scaled, cv::Size(), scale, scale, cv::INTER_AREA);
    const cv::Rect fit(0, 0, std::min(scaled.cols, panel.width), std::min(scaled.rows, panel.height));
    cv::Mat into = roi(fit);
    cv::cvtColor(scaled(fit), into, scaled.channels() == 1 ? cv::COLOR_GRAY2BGR : cv::COLOR_BGRA2BGR);
  }
  const cv::Point2f origin(static_cast<float>(panel.x), static_cast<float>(panel.y));
  for (std::size_t i = 0; i < key.size(); ++i) {
    const bool m = i < matched.size() && matched[i] != 0;
    line(canvas, key[i], origin, scale, m ? colour : kKey, m ? 2 : 1);
  }
  cv::rectangle(canvas, panel, cv::Scalar(90, 90, 90), 1);
  text(canvas, title, {panel.x + 6, panel.y + panel.height - 8});  // below the text band
}

}  // namespace

ViewFrame ViewFrame::preallocated(int width, int height) {
  ViewFrame f;
  f.image = cv::Mat(height, width, CV_8UC1, cv::Scalar(0));
  f.segments.reserve(kMaxViewLines);
  f.key_N.reserve(kMaxViewLines);
  f.key_NN.reserve(kMaxViewLines);
  f.matched_N.reserve(kMaxViewLines);
  f.matched_NN.reserve(kMaxViewLines);
  f.triplets.reserve(kMaxViewLines);
  return f;
}

void fillViewFrame(ViewFrame& out, cv::Mat& image, bool has_image, const features::Features& I_a,
                   const Navigator& navigator, const NavStep& step, core::Timestamp capture, double match_ms) {
  const NavDiagnostics& d = step.diag;
  // Same size and type by construction (RepeatPipeline::setLiveView checks): a header swap.
  if (has_image && image.size == out.image.size && image.type() == out.image.type()) cv::swap(out.image, image);
  out.has_image = has_image;
  out.frame = d.frame;
  out.capture = capture;
  const map::Map& m = navigator.map();
  const int keys = static_cast<int>(m.size());
  const auto keySegments = [&](int k, std::vector<ViewSegment>& to) {
    if (k >= 0 && k < keys) return copyCapped(to, m.key(k).features.segments, toView);
    to.clear();
    return 0;
  };
  const NavMatches matches = navigator.lastMatches();
  int left = copyCapped(out.segments, I_a.segments, toView);
  left += keySegments(d.I_N, out.key_N);
  left += keySegments(d.I_NN, out.key_NN);
  const auto pair = [](const matching::Match& x) { return ViewPair{x.a, x.b}; };
  left += copyCapped(out.matched_N, matches.N, pair);
  left += copyCapped(out.matched_NN, matches.NN, pair);
  left += copyCapped(out.triplets, matches.triplets, [](const map::ControlTriplet& t) {
    return ViewTriplet{t.a, t.N, t.NN};
  });
  out.left_out = left;
  out.key_images = keys;
  out.I_P = d.I_P;
  out.I_N = d.I_N;
  out.I_NN = d.I_NN;
  const auto identify = [&](int k, int& frame, int& segments) {
    const bool known = k >= 0 && k < keys;
    frame = known ? m.key(k).frame : -1;
    segments = known ? static_cast<int>(m.key(k).features.segments.size()) : 0;
  };
  identify(d.I_N, out.frame_N, out.segments_N);
  identify(d.I_NN, out.frame_NN, out.segments_NN);
  out.state = d.state;
  out.phase = d.phase;
  out.ibvs = d.ibvs;
  out.three_view = d.three_view;
  out.control_lines = d.control_lines;
  out.v = step.command.v;
  out.omega = step.command.omega;
  out.match_ms = match_ms;
}

void KeyImageCache::setMap(std::filesystem::path dir) {
  dir_ = std::move(dir);
  entries_.clear();
  announced_ = false;
  note_.clear();
}

std::shared_ptr<const cv::Mat> KeyImageCache::get(int id, int frame, int segments) {
  note_.clear();
  if (id < 0) return nullptr;
  if (dir_.empty()) {
    note_ = "key images: segments only (map not from a directory)";
    return nullptr;
  }
  auto it = std::find_if(entries_.begin(), entries_.end(), [id](const Entry& e) { return e.id == id; });
  if (it == entries_.end()) {
    Entry e;
    e.id = id;
    try {
      map::StoredKeyImage k = map::readKeyImage(dir_, id);
      ++loads_;
      if (k.frame != frame || k.segments != segments) {
        e.why = "key images: segments only (key " + std::to_string(id) + " in " + dir_.string() +
                " is another key image than the navigator's)";
      } else if (k.image.empty()) {
        e.why = "key images: segments only (the map stores no images)";
      } else {
        e.image = std::make_shared<const cv::Mat>(std::move(k.image));
      }
    } catch (const std::exception& ex) {
      e.why = std::string("key images: segments only (") + ex.what() + ")";
      spdlog::warn("live view: key image {}: {}", id, ex.what());
    }
    if (!announced_ && (e.image || !e.why.empty())) {  // once per map: pixels, or why none
      announced_ = true;
      spdlog::info("live view: key images from {}: {}", dir_.string(), e.image ? "pixels" : e.why);
    }
    entries_.insert(entries_.begin(), std::move(e));
    if (entries_.size() > capacity_) entries_.pop_back();
    it = entries_.begin();
  } else if (it != entries_.begin()) {
    std::rotate(entries_.begin(), it, it + 1);  // most recently used first
    it = entries_.begin();
  }
  if (!it->image) note_ = it->why;
  return it->image;
}

cv::Mat drawView(const ViewFrame& f, const ViewKeyImages& keys) {
  const int w = f.image.cols;
  const int h = f.image.rows;
  const int side = w / 2;
  cv::Mat canvas(h, w + side, CV_8UC3, cv::Scalar(20, 20, 20));
  cv::Mat left = canvas(cv::Rect(0, 0, w, h));
  if (f.has_image) cv::cvtColor(f.image, left, cv::COLOR_GRAY2BGR);

  // Which lines of each image are matched, by index (segments beyond the copy are ignored).
  const auto n_a = f.segments.size();
  std::vector<char> a_N(n_a, 0);
  std::vector<char> a_NN(n_a, 0);
  std::vector<char> k_N(f.key_N.size(), 0);
  std::vector<char> k_NN(f.key_NN.size(), 0);
  const auto mark = [](std::vector<char>& v, std::int32_t i) {
    if (i >= 0 && static_cast<std::size_t>(i) < v.size()) v[static_cast<std::size_t>(i)] = 1;
  };
  for (const ViewPair& p : f.matched_N) {
    mark(a_N, p.a);
    mark(k_N, p.key);
  }
  for (const ViewPair& p : f.matched_NN) {
    mark(a_NN, p.a);
    mark(k_NN, p.key);
  }
  for (std::size_t i = 0; i < n_a; ++i) {
    const bool n = a_N[i] != 0;
    const bool nn = a_NN[i] != 0;
    const cv::Scalar& c = n && nn ? kBoth : n ? kN : nn ? kNN : kAll;
    line(canvas, f.segments[i], {0.0F, 0.0F}, 1.0F, c, n || nn ? 2 : 1);
  }

  const int ph = h / 2;
  const float scale = static_cast<float>(side) / static_cast<float>(w);
  const cv::Rect panel_N(w, 0, side, ph);
  const cv::Rect panel_NN(w, ph, side, h - ph);
  drawKey(canvas, panel_N, scale, keys.N, f.key_N, k_N, kN,
          f.I_N >= 0 ? "I_N = key " + std::to_string(f.I_N) : "I_N: none");
  drawKey(canvas, panel_NN, scale, keys.NN, f.key_NN, k_NN, kNN,
          f.I_NN >= 0 ? "I_NN = key " + std::to_string(f.I_NN) : "I_NN: none");
  // The three-view lines joined to their place in I_N's panel.
  const cv::Point2f origin_N(static_cast<float>(panel_N.x), static_cast<float>(panel_N.y));
  for (const ViewTriplet& t : f.triplets) {
    if (t.a < 0 || static_cast<std::size_t>(t.a) >= n_a || t.N < 0 || static_cast<std::size_t>(t.N) >= f.key_N.size()) {
      continue;
    }
    cv::line(canvas, midpoint(f.segments[static_cast<std::size_t>(t.a)]),
             midpoint(f.key_N[static_cast<std::size_t>(t.N)]) * scale + origin_N, kBoth, 1, cv::LINE_AA);
  }

  // Text band: state, key images, command, counts.
  cv::rectangle(canvas, cv::Rect(0, 0, canvas.cols, 44), kBand, cv::FILLED);
  char l1[160];
  std::snprintf(l1, sizeof l1, "%s (%s)  I_P %d  I_N %d  I_NN %d  of %d   v %.3f m/s  omega %+.3f rad/s",
                toString(f.state), toString(f.phase), f.I_P, f.I_N, f.I_NN, f.key_images, f.v, f.omega);
  char l2[200];
  std::snprintf(l2, sizeof l2, "frame %llu  lines %zu  N %zu  NN %zu  3-view %zu  law %s %s (%d lines)  %.1f ms",
                static_cast<unsigned long long>(f.frame), f.segments.size(), f.matched_N.size(), f.matched_NN.size(),
                f.triplets.size(), control::toString(f.ibvs), f.three_view ? "eq.14" : "eq.13", f.control_lines,
                f.match_ms);
  text(canvas, l1, {6, 18});
  text(canvas, l2, {6, 38}, 0.45);
  if (f.left_out > 0) text(canvas, std::to_string(f.left_out) + " lines not shown", {6, h - 8}, 0.45);
  if (!keys.note.empty()) text(canvas, keys.note, {6, h - 26}, 0.4);
  return canvas;
}

cv::Mat drawPlaceholder(int width, int height, const std::string& message) {
  cv::Mat canvas(height, width + width / 2, CV_8UC3, cv::Scalar(20, 20, 20));
  text(canvas, "linenav live view", {20, height / 2 - 20}, 0.8);
  text(canvas, message, {20, height / 2 + 16}, 0.6);
  return canvas;
}

std::string encodeJpeg(const cv::Mat& bgr, int quality) {
  std::vector<unsigned char> buf;
  if (!cv::imencode(".jpg", bgr, buf, {cv::IMWRITE_JPEG_QUALITY, quality})) {
    throw std::runtime_error("live view: JPEG encoding failed");
  }
  return {buf.begin(), buf.end()};
}

nlohmann::json toJson(const LiveViewStats& s) {
  return {{"url", s.url},
          {"stream", s.url + "stream.mjpg"},
          {"frame", s.url + "frame.jpg"},
          {"frames_published", s.frames_published},
          {"frames_drawn", s.frames_drawn},
          {"placeholders", s.placeholders},
          {"draw_ms_last", s.draw_ms_last},
          {"draw_ms_max", s.draw_ms_max},
          {"jpeg_bytes_last", s.jpeg_bytes_last},
          {"key_image_loads", s.key_image_loads},
          {"clients", s.server.clients},
          {"viewers", s.server.viewers},
          {"accepted", s.server.accepted},
          {"frames_sent", s.server.frames_sent},
          {"frames_dropped", s.server.frames_dropped},
          {"slow_closed", s.server.slow_closed},
          {"rejected", s.server.rejected},
          {"bad_requests", s.server.bad_requests},
          {"bytes_sent", s.server.bytes_sent}};
}

LiveView::LiveView(const core::ViewConfig& config, int width, int height)
    : config_(config),
      slot_(width, height),
      server_(ViewServerOptions{config.bind, config.port, config.max_clients, config.client_timeout_s}) {
  thread_ = core::startThread(core::ThreadOptions{"ln-view", std::nullopt, std::nullopt},
                              [this](std::stop_token s) { run(s); });
  spdlog::info("live view on {} (stream {}stream.mjpg)", url(), url());
}

LiveView::~LiveView() {
  thread_.request_stop();
  if (thread_.joinable()) thread_.join();
  slot_.setWanted(false);
}

std::string LiveView::url() const {
  const std::string host = config_.bind == "0.0.0.0" ? std::string("127.0.0.1") : config_.bind;
  return "http://" + host + ":" + std::to_string(server_.port()) + "/";
}

LiveViewStats LiveView::stats() const {
  LiveViewStats s;
  s.url = url();
  s.frames_published = slot_.published();
  s.frames_drawn = drawn_.load(std::memory_order_relaxed);
  s.placeholders = placeholders_.load(std::memory_order_relaxed);
  s.draw_ms_last = draw_ms_last_.load(std::memory_order_relaxed);
  s.draw_ms_max = draw_ms_max_.load(std::memory_order_relaxed);
  s.jpeg_bytes_last = jpeg_bytes_last_.load(std::memory_order_relaxed);
  s.key_image_loads = key_image_loads_.load(std::memory_order_relaxed);
  s.server = server_.stats();
  return s;
}

void LiveView::setMapDirectory(std::filesystem::path dir) {
  const std::lock_guard lock(map_mutex_);
  map_dir_ = std::move(dir);
  ++map_generation_;
}

void LiveView::run(std::stop_token stop) {
  KeyImageCache key_images;
  std::uint64_t map_generation = 0;
  const core::Duration period = core::fromSeconds(1.0 / config_.max_fps);
  core::Timestamp last_frame = core::now() - kPlaceholderAfter;
  core::Timestamp last_placeholder{};
  core::Timestamp next = core::now();
  bool viewing = false;
  while (!stop.stop_requested()) {
    core::sleepUntil(next);
    const core::Timestamp now = core::now();
    next = std::max(next + period, now);  // at most max_fps, never a burst to catch up
    const bool viewers = server_.viewers() > 0;
    slot_.setWanted(viewers);
    if (viewers && !viewing) (void)slot_.buffer().take();  // a frame left from before nobody watched: stale
    viewing = viewers;
    if (!viewers) {
      next = now + 20ms;  // notice a new viewer soon, draw nothing
      continue;
    }
    try {
      cv::Mat picture;
      if (const ViewFrame* f = slot_.buffer().take()) {
        {
          const std::lock_guard lock(map_mutex_);
          if (map_generation_ != map_generation) {
            map_generation = map_generation_;
            key_images.setMap(map_dir_);
          }
        }
        // Read from disk here, in the view thread, only when I_N or I_NN is not cached.
        ViewKeyImages keys;
        keys.N = key_images.get(f->I_N, f->frame_N, f->segments_N);
        keys.note = key_images.note();
        keys.NN = key_images.get(f->I_NN, f->frame_NN, f->segments_NN);
        if (keys.note.empty()) keys.note = key_images.note();
        key_image_loads_.store(key_images.loads(), std::memory_order_relaxed);
        picture = drawView(*f, keys);
        last_frame = now;
        drawn_.fetch_add(1, std::memory_order_relaxed);
      } else if (now - last_frame >= kPlaceholderAfter && now - last_placeholder >= kPlaceholderAfter) {
        picture = drawPlaceholder(slot_.width(), slot_.height(),
                                  "no repeat running: no frame for " +
                                      std::to_string(static_cast<int>(core::toSeconds(now - last_frame))) + " s");
        last_placeholder = now;
        placeholders_.fetch_add(1, std::memory_order_relaxed);
      }
      if (picture.empty()) continue;
      auto jpeg = std::make_shared<const std::string>(encodeJpeg(picture, config_.jpeg_quality));
      const double ms = core::toSeconds(core::now() - now) * 1e3;
      draw_ms_last_.store(ms, std::memory_order_relaxed);
      if (ms > draw_ms_max_.load(std::memory_order_relaxed)) draw_ms_max_.store(ms, std::memory_order_relaxed);
      jpeg_bytes_last_.store(jpeg->size(), std::memory_order_relaxed);
      server_.publish(std::move(jpeg));
    } catch (const std::exception& e) {
      spdlog::warn("live view: {}", e.what());
      next = core::now() + 1s;
    }
  }
}

}  // namespace linenav::pipeline
