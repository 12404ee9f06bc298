// SPDX-License-Identifier: MIT
// Key image selection during mapping (Sec. II-C, Fig. 1), online: one frame at a time.
//
// The first frame is a key image I_k. Its lines are tracked through the following frames:
// with I_c-1 and I_c the two most recent frames, {M_kcp} are the matches I_k <-> I_c-1; the
// lines of I_k present in {M_kcp} are matched with I_c to give {M_kcc}; the lines common to
// both give three-view correspondences (I_k, I_c-1, I_c), checked by a trifocal tensor with
// RANSAC. When fewer than min_three_view_matches triplets remain or the inlier ratio is below
// min_inlier_ratio, I_c-1 becomes the new key image and I_c the new I_c-1 ({M_kcp} is then
// the full two-view match of the new I_k with it). Otherwise {M_kcc} becomes {M_kcp}: only
// the still-tracked lines of I_k continue. finish() stores the last frame too (it tells the
// robot where to stop).
//
// Departure from the paper (rematch_key_lines, on by default): {M_kcp} for the next frame is
// the full two-view match of I_k with I_c, not {M_kcc}. Reusing {M_kcc} drops for good any
// line of I_k the matcher misses in one single frame; with EDLines + LBD about a quarter of
// the lines flicker out between frames 2.5 cm apart (measured in the simulated corridor:
// 146 of 189 lines matched to the next frame), so the tracked set shrinks geometrically
// (23 lines left after 0.5 m) although a direct match of I_k with I_c still finds 70 lines
// there and 32 after 1 m. The triplets remain lines of I_k matched in both I_c-1 and I_c
// and checked by the trifocal tensor; the price is one unrestricted match per frame instead
// of a restricted one, which an offline mapping can afford (Sec. II-C: "it is not always
// necessary to perform the mapping in real time").
//
// Per-frame cost: two two-view matches (one restricted to the tracked lines) and one RANSAC;
// the matcher's and the selector's buffers are reused across frames.
#pragma once

#include <opencv2/core.hpp>

#include <optional>
#include <vector>

#include "linenav/core/types.hpp"
#include "linenav/pipeline/features/features.hpp"
#include "linenav/pipeline/matching/match.hpp"
#include "linenav/pipeline/matching/trifocal.hpp"

namespace linenav::map {

struct SelectorParams {
  // Sec. II-C says "less than 20"; 30 keeps the key images about as dense as 20 did before the
  // descriptors were computed on a smoothed image (features.describe_smoothing_px), which
  // tracks lines further: the simulated corridor has 72 key images with 30, 55 with 20.
  int min_three_view_matches = 30;
  double min_inlier_ratio = 0.5;    // Sec. II-C "less than 0.5"
  // Three views that have barely moved (median displacement of the tracked segments'
  // midpoints between I_k and I_c below this, px) define no well-conditioned trifocal tensor:
  // RANSAC then finds few inliers at its ~2 px threshold although the lines are tracked. Such
  // a frame counts as tracked without RANSAC, so a robot that stands still or creeps (start,
  // end of the path) does not fill the map with key images.
  double min_motion_px = 4.0;
  bool rematch_key_lines = true;  // see the file comment; false = the paper's {M_kcc} -> {M_kcp}
  // In a view with few lines (a bare wall in a corridor turn) I_k shares fewer than
  // min_three_view_matches lines even with the very next frame, and the absolute criterion
  // would make every frame a key image: measured, 35 key images over 0.8 m of the simulated
  // corridor's first turn, closer together than a repeat run can switch them. Below
  // min_three_view_matches a frame therefore only becomes a key image when its triplets have
  // also fallen below this fraction of the lines I_k shared with its first successor, or
  // below the 13 a trifocal tensor needs. 0 = the paper's absolute criterion alone.
  double min_three_view_fraction = 0.6;
  matching::Match2Options match;
  matching::RansacOptions ransac;
};

// One frame as the selector sees it; `image` and `pose` are kept only for frames that
// become key images.
struct MapFrame {
  int index = 0;
  double time_s = 0.0;
  std::optional<core::Pose2> pose;
  features::Features features;
  cv::Mat image;
};

// Why a frame became a key image.
enum class KeyReason : std::uint8_t { first, few_matches, low_inlier_ratio, last };
[[nodiscard]] const char* toString(KeyReason r) noexcept;

struct SelectedKey {
  MapFrame frame;
  KeyReason reason = KeyReason::first;
  int three_view_matches = 0;  // of the frame that triggered the selection (0 for first/last)
  double inlier_ratio = 0.0;
};

// The last frame's tracking figures, for progress output and tests.
struct TrackStats {
  bool checked = false;  // a three-view check ran on this frame
  int tracked = 0;      // |{M_kcp}| before this frame
  int three_view = 0;   // triplets (I_k, I_c-1, I_c)
  int inliers = 0;
  double inlier_ratio = 0.0;
  double motion_px = 0.0;  // median midpoint displacement I_k -> I_c of the triplets
};

class KeyImageSelector {
 public:
  explicit KeyImageSelector(SelectorParams params = {});

  // Feeds the next frame; returns the key image it caused (the first frame itself, or the
  // previous frame I_c-1), if any. The frame is moved in and kept as the new I_c-1.
  [[nodiscard]] std::optional<SelectedKey> feed(MapFrame frame);
  // After the last frame: the last frame as a key image, unless it already is one (a
  // one-frame sequence) or no frame was fed.
  [[nodiscard]] std::optional<SelectedKey> finish();

  [[nodiscard]] const TrackStats& lastStats() const noexcept { return stats_; }
  [[nodiscard]] int framesSeen() const noexcept { return frames_; }
  [[nodiscard]] const SelectorParams& params() const noexcept { return params_; }

 private:
  // The matches I_k <-> previous frame restricted to `subset` (all of I_k when empty).
  void trackInto(const features::Features& target, std::span<const int> subset, std::vector<matching::Match>& out);

  SelectorParams params_;
  matching::Matcher matcher_;
  std::optional<MapFrame> key_;   // I_k
  std::optional<MapFrame> prev_;  // I_c-1
  bool prev_is_key_ = false;      // I_c-1 is I_k (only right after the first frame)
  std::vector<matching::Match> m_kcp_;
  std::vector<matching::Match> m_kcc_;
  std::vector<int> subset_;
  std::vector<int> prev_of_key_;  // I_k segment -> matched I_c-1 segment, -1 if none
  std::vector<matching::TripletMatch> triplets_;
  std::vector<matching::LineTriplet> line_triplets_;
  std::vector<double> motion_;
  int key_shared_ = 0;  // |{M_kcp}| of I_k with its first successor
  TrackStats stats_;
  int frames_ = 0;
};

// Offline: the whole sequence at once; returns the selected key images in order.
[[nodiscard]] std::vector<SelectedKey> selectKeyImages(std::vector<MapFrame> frames, const SelectorParams& params = {});

}  // namespace linenav::map
