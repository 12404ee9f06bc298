// SPDX-License-Identifier: MIT
// Localization in the map (Sec. II-D).
//
// Initial localization: the current image I_a is matched (two views) with every key image;
// the key image I_k with the most matches and, of its graph neighbours, the one with the
// second-most give I_P and I_N (in teach order: I_a lies between them). It fails when even
// the best count is below min_matches, since a handful of matches says nothing about the
// place (the paper's Discussion: "false results when there are few matches").
//
// Successive localization: I_a is matched with I_P, I_N and I_NN only; the three-view counts
// n(I_a, I_N, I_NN) and n(I_P, I_a, I_N) are the lines of I_a matched in both key images
// (three-view chaining through I_a, Fig. 1). map::KeySwitcher decides from the counts
// whether to switch, whether the map has ended and whether localization is lost. The
// matches of the frame stay available (triplets for the control law) until the next call.
//
// Repeated textures (beyond the paper): with ambiguity_ratio > 0 every two-view match list
// of the localizer (initial and successive) is passed through matching::dropAmbiguous, so a
// line with a look-alike as plausible in position (a locker's edge and its neighbour's) counts
// and steers for nothing. A switch the KeySwitcher takes back (SwitchDecision::revert,
// SwitchingParams::trial_frames) restores the placement before it, and the image is compared
// again with those key images, so its matches and triplets are the reverted placement's.
//
// Buffers (match lists, per-key counts) are reused across frames.
#pragma once

#include <span>
#include <vector>

#include "linenav/pipeline/features/features.hpp"
#include "linenav/pipeline/map/map.hpp"
#include "linenav/pipeline/map/switching.hpp"
#include "linenav/pipeline/matching/match.hpp"

namespace linenav::map {

struct LocalizerParams {
  matching::Match2Options match;
  SwitchingParams switching;
  int min_matches = 8;  // initial localization needs at least this many two-view matches
  // Initial localization: when I_k has a neighbour on both sides, take the side whose
  // segment's two key images share more lines of I_a (three-view chaining, as n(I_P, I_a, I_N)
  // of the successive criteria) rather than the neighbour with the second-most two-view
  // matches. false = the paper's rule.
  bool segment_check = true;
  // matching::dropAmbiguous's ratio for every match list; 0 = keep them all (the paper).
  double ambiguity_ratio = 0.0;
};

struct Placement {
  int I_P = -1;
  int I_N = -1;
  int I_NN = -1;  // -1 at the end of the map
  [[nodiscard]] bool valid() const noexcept { return I_P >= 0 && I_N >= 0; }
};

struct InitialResult {
  bool ok = false;
  Placement placement;
  int best = -1;          // I_k
  int best_matches = 0;
  int second_matches = 0;  // of the chosen neighbour
};

struct SuccessiveResult {
  MatchCounts counts;
  SwitchDecision decision = SwitchDecision::stay;
  Placement used;  // the key images this frame was compared with
  bool reverted = false;  // the last switch was taken back; `used` is the placement before it
  int ambiguous = 0;      // matches left out as ambiguous (ambiguity_ratio)
};

// A line of I_a matched in I_N and, when available, in I_NN (segment indices).
struct ControlTriplet {
  int a = -1;
  int N = -1;
  int NN = -1;
};

class Localizer {
 public:
  // The map must outlive the localizer. Throws std::invalid_argument for a map with fewer
  // than two key images (nothing to navigate between).
  Localizer(const Map& map, LocalizerParams params = {});

  [[nodiscard]] InitialResult initial(const features::Features& I_a);
  // The same over the key images first..last only (clamped to the map; the others count 0
  // matches): re-localization near a known place, e.g. after the matches of a bare turn ran
  // out. Throws std::invalid_argument for first > last.
  [[nodiscard]] InitialResult initialWithin(const features::Features& I_a, int first, int last);
  // Places the robot (after initial localization or by the caller) and resets the switcher.
  void place(const Placement& p);
  [[nodiscard]] SuccessiveResult successive(const features::Features& I_a);

  [[nodiscard]] const Placement& placement() const noexcept { return placement_; }
  // Of the last initial() call: two-view matches with each key image.
  [[nodiscard]] const std::vector<int>& initialCounts() const noexcept { return initial_counts_; }
  // Of the last successive() call: lines of I_a matched in both I_N and I_NN, and the
  // two-view matches of I_a with I_N.
  [[nodiscard]] std::span<const ControlTriplet> triplets() const noexcept { return triplets_; }
  [[nodiscard]] std::span<const matching::Match> matchesN() const noexcept { return m_aN_; }
  [[nodiscard]] std::span<const matching::Match> matchesNN() const noexcept { return m_aNN_; }
  [[nodiscard]] std::span<const matching::Match> matchesP() const noexcept { return m_aP_; }
  [[nodiscard]] const KeySwitcher& switcher() const noexcept { return switcher_; }

 private:
  const Map& map_;
  LocalizerParams params_;
  matching::Matcher matcher_;
  // Lines of I_a matched in key image k and marked in in_P_ (matched in I_k).
  [[nodiscard]] int linesAlsoIn(const features::Features& I_a, int k);
  // Two-view matching of I_a with key image k, ambiguous matches left out (ambiguity_ratio).
  void match2(const features::Features& I_a, int k, std::vector<matching::Match>& out);

  KeySwitcher switcher_;
  Placement placement_;
  Placement previous_;  // before the last switch, while it may be taken back
  int ambiguous_ = 0;   // left out since the last successive() began
  std::vector<int> initial_counts_;
  std::vector<matching::Match> scratch_;
  std::vector<matching::Match> m_aP_;
  std::vector<matching::Match> m_aN_;
  std::vector<matching::Match> m_aNN_;
  std::vector<int> in_P_;   // I_a segment -> matched I_P segment, -1 if none
  std::vector<int> in_NN_;  // I_a segment -> matched I_NN segment, -1 if none
  std::vector<ControlTriplet> triplets_;
};

}  // namespace linenav::map
