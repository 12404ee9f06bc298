// SPDX-License-Identifier: MIT
// Two- and three-view line matching after Zhang and Koch (the paper's reference [20]) and the
// paper's Fig. 1.
//
// Two views: candidates are mutual nearest neighbours in Hamming distance of the line band
// descriptors that pass a ratio test; then unary geometric filters (the direction change must
// agree with the dominant image rotation, lengths must be comparable, the segments must
// overlap along the line) and a pairwise-consistency (topological) filter: for two correct
// matches the angle between the two lines and the side of one segment with respect to the
// other line are preserved, so the candidate that disagrees with most others is removed until
// all agree with most. Everything is deterministic: ties go to the lower index.
//
// Three views: a is matched to b, then only a's matched lines are matched to c, and the lines
// matched in both are returned as index triplets, when the b and c segments also agree
// (descriptor distance, nearest neighbour, direction change).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "linenav/core/config.hpp"
#include "linenav/pipeline/features/features.hpp"
#include "linenav/pipeline/matching/trifocal.hpp"

namespace linenav::matching {

struct Match2Options {
  double ratio = 0.85;                 // best / second-best Hamming distance must be below
  double max_distance_fraction = 0.3;  // best distance at most this fraction of the descriptor bits
  bool mutual = true;
  double rotation_tolerance = 0.3;     // rad, around the dominant direction change
  double min_length_ratio = 0.3;       // shorter / longer segment
  double max_gap_px = 60.0;            // along the line, between the two segments (0 = overlapping)
  double max_offset_px = 120.0;        // across the line, b's midpoint to a's line
  bool topological = true;
  double pair_angle_tolerance = 0.2;   // rad, change of the angle between two matched lines
  double side_margin_px = 2.0;         // endpoints this close to a line count as on neither side
  double min_consistency = 0.8;        // fraction of decided pairs a kept match must agree with
  // Three views: a triplet (a, b, c) also needs c to be the nearest segment of c to b in
  // descriptor distance. On the synthetic corridor (match_test.cpp) it removes half of the
  // wrong triplets (FastLbd, descriptors on the smoothed image: precision 0.972 -> 0.983) for
  // 2% of the correct ones; false keeps the paper's chaining through a alone.
  bool three_view_nearest = true;

  // The defaults with the keys of the config's matching section.
  [[nodiscard]] static Match2Options fromConfig(const core::MatchingConfig& c);
};

struct Match {
  int a = -1;  // index into the first view's segments
  int b = -1;  // index into the second view's segments
  int distance = 0;  // Hamming, bits
};

struct TripletMatch {
  int a = -1;
  int b = -1;
  int c = -1;
};

// Counts after each stage of the last match2 call, for tuning and diagnostics.
struct Match2Stats {
  int descriptor_candidates = 0;  // after ratio test, mutual check and distance cap
  int after_geometry = 0;
  int after_topology = 0;
  double dominant_rotation = 0.0;  // rad, b direction minus a direction
};

// Keeps its buffers across calls; one per thread.
class Matcher {
 public:
  explicit Matcher(Match2Options options = {}) : options_(options) {}

  // Matches a to b; when `subset_a` is not empty only those segments of a take part.
  // Throws std::invalid_argument when the two views carry different descriptor kinds.
  void match2(const features::Features& a, const features::Features& b, std::vector<Match>& out,
              std::span<const int> subset_a = {});
  // Fig. 1: a to b, then a's matched lines to c; triplets sorted by a.
  void match3(const features::Features& a, const features::Features& b, const features::Features& c,
              std::vector<TripletMatch>& out);

  [[nodiscard]] const Match2Stats& stats() const noexcept { return stats_; }
  [[nodiscard]] const Match2Options& options() const noexcept { return options_; }

 private:
  Match2Options options_;
  Match2Stats stats_;
  std::vector<int> rows_;
  std::vector<std::uint16_t> dist_;  // best and second-best distance per row
  std::vector<Match> row_best_;
  std::vector<int> col_best_;
  std::vector<int> col_best_d_;
  std::vector<Match> cand_;
  std::vector<Match> ab_;
  double ab_rotation_ = 0.0;
  std::vector<Match> ac_;
  std::vector<int> subset_;
  std::vector<double> delta_;
  std::vector<std::uint8_t> bad_;  // pairwise inconsistency matrix
  std::vector<int> bad_count_;
  std::vector<int> decided_count_;
  std::vector<std::uint8_t> alive_;
};

[[nodiscard]] std::vector<Match> match2(const features::Features& a, const features::Features& b,
                                        const Match2Options& options = {});
[[nodiscard]] std::vector<TripletMatch> match3(const features::Features& a, const features::Features& b,
                                               const features::Features& c, const Match2Options& options = {});

// Ambiguity among look-alike lines (repeated textures: rows of lockers, identical doors,
// radiator fins, ceiling tiles), beyond the paper. The ratio test of match2 compares a line's
// best descriptor distance with its second-best over the whole other view, so one look-alike
// a little further in descriptor space passes it, and which of two identical lockers' edges is
// "best" is then noise. Here a match (a_i, b_j) of descriptor distance d is ambiguous when a
// rival exists: a segment b_k (k != j) of the second view that is
//   - about as close in descriptor: d >= ratio * d(a_i, b_k), and
//   - as plausible in position: it passes the same geometric tests for a_i as b_j did (its
//     direction change within rotation_tolerance of the dominant rotation, length ratio, gap
//     along and offset across a_i's line) and the same pairwise test against the other
//     matches (angles between lines and sides kept for min_consistency of them: a look-alike
//     on the wrong side of a line matched in between is no rival), and
//   - at another place: its midpoint is more than kSamePlacePx (3 px) from b_j's line or its
//     direction differs by more than rotation_tolerance / 2, so choosing it would move the
//     line in the image (a double edge of the same line is not a rival);
// or, the same way round, a segment a_k (k != i) of the first view is such a rival of a_i for
// b_j. Ambiguous matches are removed from `matches` (their count returned): such a line votes
// neither in the switching counts nor in the control law. `dominant_rotation` is the one
// match2 found for these two views (Matcher::stats()), `options` the geometry it used.
// Reuses a per-thread buffer; ratio <= 0 removes nothing.
int dropAmbiguous(const features::Features& a, const features::Features& b, std::vector<Match>& matches,
                  double dominant_rotation, const Match2Options& options, double ratio);

// Line triplets for the trifocal tensor with view 1 = `v1` (its endpoints feed the transfer
// residual), in normalized coordinates.
[[nodiscard]] std::vector<LineTriplet> lineTriplets(const features::Features& v1, const features::Features& v2,
                                                    const features::Features& v3,
                                                    std::span<const TripletMatch> triplets);

}  // namespace linenav::matching
