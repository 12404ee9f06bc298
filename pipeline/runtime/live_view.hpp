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
// panel by a thin line. The key images' panels show the key image itself with its segments
// over it, unmatched grey, matched in the same colours. The daemon loads maps without
// pixels, so the view thread reads a key image's pixels from the map directory
// (map::readKeyImage: seal, manifest, lstat, size and checksum checked) when I_N or I_NN
// changes and keeps the last few (KeyImageCache); the stages never wait for it. A map saved
// without images (or a key image that is not the one the navigator holds, e.g. a map
// rebuilt on disk meanwhile) shows the segments only, and the text band says why.
#pragma once

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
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
  // Which key images these are (teach frame, segment count): the view thread checks that the
  // key image it reads from the map directory is the same one.
  int frame_N = -1;
  int frame_NN = -1;
  int segments_N = 0;
  int segments_NN = 0;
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

// Key images' pixels for the panels (either may be null: segments only), and a note for the
// text band when there are none.
struct ViewKeyImages {
  std::shared_ptr<const cv::Mat> N;
  std::shared_ptr<const cv::Mat> NN;
  std::string note;
};

// The view thread's key images, read from the map directory (map::readKeyImage) on demand
// and the last `capacity` kept. The view thread's own (no locking).
class KeyImageCache {
 public:
  explicit KeyImageCache(std::size_t capacity = 4) : capacity_(capacity) {}
  // The map the navigator runs on; empty: none on disk. Forgets what it held.
  void setMap(std::filesystem::path dir);
  // Key image `id`'s pixels when the map stores them and it is the key image with this teach
  // frame and segment count; null otherwise, with note() saying why. The image stays valid
  // after the cache drops it.
  [[nodiscard]] std::shared_ptr<const cv::Mat> get(int id, int frame, int segments);
  [[nodiscard]] const std::string& note() const noexcept { return note_; }
  [[nodiscard]] std::uint64_t loads() const noexcept { return loads_; }

 private:
  struct Entry {
    int id = -1;
    std::shared_ptr<const cv::Mat> image;  // null: none (see why)
    std::string why;
  };
  std::size_t capacity_;
  std::filesystem::path dir_;
  std::vector<Entry> entries_;  // most recently used first
  std::string note_;
  std::uint64_t loads_ = 0;
  bool announced_ = false;  // logged where this map's key images come from
};

// The overlay: the frame with its lines and a text band, the key images' panels beside it
// (BGR, frame width * 3/2 by frame height): each panel is its key image (when given) scaled
// to the panel, with the key image's segments over it.
[[nodiscard]] cv::Mat drawView(const ViewFrame& f, const ViewKeyImages& keys = {});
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
  std::uint64_t key_image_loads = 0;  // key images read from the map directory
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
  // The directory of the map the repeat runs on, for the key images' pixels; empty: none
  // (a map built in memory). Any thread; the view thread picks it up with its next frame.
  void setMapDirectory(std::filesystem::path dir);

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
  std::atomic<std::uint64_t> key_image_loads_{0};
  mutable std::mutex map_mutex_;  // guards map_dir_, map_generation_ (control thread vs view thread)
  std::filesystem::path map_dir_;
  std::uint64_t map_generation_ = 0;
  std::jthread thread_;
};

}  // namespace linenav::pipeline
