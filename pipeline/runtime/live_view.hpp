// SPDX-License-Identifier: MIT
// The live view (issue 17, "see it run"): the current camera frame with its detected
// segments, the lines matched to I_N and I_NN in colour and those key images beside it, with
// the navigator's state and command, served as MJPEG over HTTP (view_server.hpp).
//
// How it stays off the per-frame path's deadline:
// - The match stage, after each frame and only while a viewer is connected (ViewSlot::wanted),
//   fills the writer's buffer of a wait-free triple buffer (core::TripleBuffer) with what the
//   overlay needs, then publishes it: the grey image is handed over by swapping image buffers
//   (the extract stage copied the frame into the features slot's view image before returning
//   the camera frame to its pool), and the segments, matches and key image segments are copied
//   into vectors of fixed capacity (kMaxViewLines; more are counted as left out). No lock, no
//   allocation, no wait: a few microseconds, inside the stages' measured latencies.
// - A normal-priority thread (ln-view, never one of the real-time stages) takes the newest
//   frame at most view.max_fps times a second, and only while the server has viewers; draws
//   the overlay and encodes the JPEG; and publishes it to the server, which hands the same
//   bytes to every viewer and drops frames for a viewer still taking an older one.
// - Without a repeat running (idle, paused, teach) the thread sends a placeholder frame saying
//   so once a second, so a viewer sees why there is no picture.
//
// Colours (BGR): every segment of the frame orange; matched with I_N green, with I_NN blue,
// with both (the three-view lines eq. 14 steers on) magenta, joined to their place in I_N's
// panel by a thin line. The key images' panels show their segments (the daemon loads maps
// without pixels) in grey, matched ones in the same colours.
#pragma once

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "linenav/core/clock.hpp"
#include "linenav/core/config.hpp"
#include "linenav/core/triple_buffer.hpp"
#include "linenav/pipeline/features/features.hpp"
#include "linenav/pipeline/map/navigator.hpp"
#include "linenav/pipeline/runtime/view_server.hpp"

namespace linenav::pipeline {

// Lines kept per list of a view frame; a frame with more counts the rest in `left_out`.
inline constexpr std::size_t kMaxViewLines = 2048;

struct ViewSegment {
  float ax = 0.0F;
  float ay = 0.0F;
  float bx = 0.0F;
  float by = 0.0F;
};
// A line of the frame (index into ViewFrame::segments) matched with a key image's.
struct ViewPair {
  std::int32_t a = -1;
  std::int32_t key = -1;
};
struct ViewTriplet {
  std::int32_t a = -1;
  std::int32_t N = -1;
  std::int32_t NN = -1;
};

// One frame as the match stage saw it: everything the overlay needs, nothing borrowed.
struct ViewFrame {
  cv::Mat image;  // CV_8UC1, the camera's size
  bool has_image = false;
  std::uint64_t frame = 0;  // the navigator's frame number
  core::Timestamp capture{};
  std::vector<ViewSegment> segments;  // I_a
  std::vector<ViewSegment> key_N;     // I_N's segments
  std::vector<ViewSegment> key_NN;    // I_NN's
  std::vector<ViewPair> matched_N;
  std::vector<ViewPair> matched_NN;
  std::vector<ViewTriplet> triplets;
  int left_out = 0;  // lines over kMaxViewLines in any list
  int key_images = 0;
  int I_P = -1;
  int I_N = -1;
  int I_NN = -1;
  NavState state = NavState::initializing;
  NavPhase phase = NavPhase::initializing;
  control::IbvsStatus ibvs = control::IbvsStatus::too_few_lines;
  bool three_view = false;
  int control_lines = 0;
  double v = 0.0;
  double omega = 0.0;
  double match_ms = 0.0;  // capture to the end of the match stage

  // Preallocated: an image of width x height and every list at kMaxViewLines.
  static ViewFrame preallocated(int width, int height);
};

// What the pipeline writes into and the view thread reads from.
class ViewSlot {
 public:
  ViewSlot(int width, int height)
      : buffer_([width, height] { return ViewFrame::preallocated(width, height); }), width_(width), height_(height) {}

  // The match stage: nothing to do while false (no viewer).
  [[nodiscard]] bool wanted() const noexcept { return wanted_.load(std::memory_order_relaxed); }
  void setWanted(bool w) noexcept { wanted_.store(w, std::memory_order_relaxed); }
  [[nodiscard]] core::TripleBuffer<ViewFrame>& buffer() noexcept { return buffer_; }
  [[nodiscard]] std::uint64_t published() const noexcept { return buffer_.published(); }
  [[nodiscard]] int width() const noexcept { return width_; }
  [[nodiscard]] int height() const noexcept { return height_; }

 private:
  core::TripleBuffer<ViewFrame> buffer_;
  std::atomic<bool> wanted_{false};
  int width_;
  int height_;
};

// Fills `out` (the writer's buffer) from one navigated frame. `image`, when has_image, is
// swapped into out.image (both of the camera's size: no copy, no allocation). Copies at most
// kMaxViewLines per list.
void fillViewFrame(ViewFrame& out, cv::Mat& image, bool has_image, const features::Features& I_a,
                   const Navigator& navigator, const NavStep& step, core::Timestamp capture, double match_ms);

// The overlay: the frame with its lines and a text band, the key images' panels beside it
// (BGR, frame width * 3/2 by frame height).
[[nodiscard]] cv::Mat drawView(const ViewFrame& f);
// A frame of the given size saying why there is no picture.
[[nodiscard]] cv::Mat drawPlaceholder(int width, int height, const std::string& text);
[[nodiscard]] std::string encodeJpeg(const cv::Mat& bgr, int quality);

struct LiveViewStats {
  std::string url;                     // the page; the stream is url + "stream.mjpg"
  std::uint64_t frames_published = 0;  // by the pipeline (all frames while wanted)
  std::uint64_t frames_drawn = 0;
  std::uint64_t placeholders = 0;
  double draw_ms_last = 0.0;  // drawing and encoding one frame
  double draw_ms_max = 0.0;
  std::size_t jpeg_bytes_last = 0;
  ViewServerStats server;
};

// {"url", "stream", "frame", counters...} for the control socket's `view` reply.
[[nodiscard]] nlohmann::json toJson(const LiveViewStats& s);

class LiveView {
 public:
  // Binds the server (view.bind, view.port) and starts the view thread. Throws
  // std::runtime_error naming the address when it cannot listen.
  LiveView(const core::ViewConfig& config, int width, int height);
  ~LiveView();
  LiveView(const LiveView&) = delete;
  LiveView& operator=(const LiveView&) = delete;

  [[nodiscard]] ViewSlot& slot() noexcept { return slot_; }
  [[nodiscard]] int port() const noexcept { return server_.port(); }
  [[nodiscard]] std::string url() const;
  [[nodiscard]] LiveViewStats stats() const;

 private:
  void run(std::stop_token stop);

  core::ViewConfig config_;
  ViewSlot slot_;
  ViewServer server_;
  std::atomic<std::uint64_t> drawn_{0};
  std::atomic<std::uint64_t> placeholders_{0};
  std::atomic<double> draw_ms_last_{0.0};
  std::atomic<double> draw_ms_max_{0.0};
  std::atomic<std::size_t> jpeg_bytes_last_{0};
  std::jthread thread_;
};

}  // namespace linenav::pipeline
