// SPDX-License-Identifier: MIT
// Successive localization (Sec. II-D.2) as pure logic on match counts: when to switch key
// images, when the map ends, when localization is lost.
//
// Per acquired image I_a the caller reports the line matches with the three key images
// around it: I_P (previous), I_N (next) and I_NN (second next). With n(...) the number of
// lines matched between the images in the brackets, the paper's criteria are
//   C1: n(I_a, I_N, I_NN) > n(I_P, I_a, I_N)                              (three-view)
//   C2: n(I_a, I_NN) > n(I_a, I_N) and n(I_a, I_NN) > n(I_P, I_a)          (two-view)
// and the key images are switched (I_N becomes I_P, I_NN becomes I_N, the one after I_NN
// becomes I_NN) when C1 or C2 holds on two consecutive images; each of the two images may
// satisfy either criterion. After a switch the count restarts, since the next images are
// compared with a new triple.
//
// End of map: when there is no I_NN, I_N is the last image of the teach run and the robot
// must stop (the paper stops there rather than drive out of the mapped environment). With
// end_at_last_key = false the switcher leaves the end to its caller (the Navigator drives on
// to the last key image's view, navigation.end_approach) and only stays there.
//
// Provisional switches (trial_frames > 0, beyond the paper): for trial_frames images after a
// switch, a collapse of the new I_N's matches - n(I_a, I_N) below collapse_ratio times the
// n(I_a, I_NN) that the switching image had with the same key image, while the old I_N (now
// I_P) still matches more lines, n(I_P, I_a) > n(I_a, I_N) - takes the switch back
// (`revert`): the counts that made it were inflated (look-alike lines of a repeated texture
// matched I_NN) or the switch came too early in a turn, and steering on a key image that
// shares a handful of lines with the view is what turned the robot the wrong way in front
// of a row of lockers. The switch is trusted earlier once n(I_a, I_N) >= n(I_P, I_a). The
// image that caused a revert is compared again with the old key images by the caller, and
// that second update() call of the same image only reports `stay` (nothing is counted twice).
//
// Lost: a frame is poor when even its best two-view count, max(n(I_P, I_a), n(I_a, I_N),
// n(I_a, I_NN)), is below min_matches; lost_after_frames poor frames in a row mean the robot
// no longer knows where it is. `lost` is latched until reset() (after initial localization
// ran again), so a lucky frame cannot restart a robot that was told to stop.
//
// Precedence within one frame: end of map, then lost, then revert, then switch.
#pragma once

#include <cstdint>

#include "linenav/core/config.hpp"

namespace linenav::map {

struct MatchCounts {
  int n_a_N_NN = 0;    // n(I_a, I_N, I_NN), three-view
  int n_P_a_N = 0;     // n(I_P, I_a, I_N), three-view
  int n_a_NN = 0;      // n(I_a, I_NN)
  int n_a_N = 0;       // n(I_a, I_N)
  int n_P_a = 0;       // n(I_P, I_a)
  bool has_NN = true;  // false at the end of the map: I_N is the last key image
};

enum class SwitchDecision : std::uint8_t {
  stay,         // keep I_P, I_N, I_NN
  switch_next,  // advance: I_P <- I_N, I_N <- I_NN, I_NN <- next
  end_of_map,   // stop the robot
  lost,         // stop the robot and re-run initial localization
  revert,       // take the last switch back: I_P, I_N, I_NN as before it (trial_frames)
};

[[nodiscard]] const char* toString(SwitchDecision d) noexcept;

struct SwitchingParams {
  int consecutive = 2;         // images in a row that must satisfy C1 or C2 (the paper: 2)
  int min_matches = 8;         // a frame whose best two-view count is below this is poor
  int lost_after_frames = 10;  // this many poor frames in a row = lost
  bool end_at_last_key = true;  // end_of_map once I_N is the last key image (the paper)
  int trial_frames = 0;         // images a switch stays provisional (0 = trusted at once, the paper)
  double collapse_ratio = 0.5;  // of the new I_N's matches at the switch, below which it collapsed

  [[nodiscard]] static SwitchingParams fromConfig(const core::NavigationConfig& c) noexcept;
};

// C1 and C2 on one frame's counts.
[[nodiscard]] bool criterion1(const MatchCounts& n) noexcept;
[[nodiscard]] bool criterion2(const MatchCounts& n) noexcept;

class KeySwitcher {
 public:
  // Throws std::invalid_argument naming the parameter at fault.
  explicit KeySwitcher(SwitchingParams params = {});

  // One acquired image. Throws std::invalid_argument for a negative count (naming it).
  [[nodiscard]] SwitchDecision update(const MatchCounts& counts);

  // Forget the history (after initial localization).
  void reset() noexcept;

  [[nodiscard]] int consecutiveHits() const noexcept { return hits_; }
  [[nodiscard]] int consecutivePoor() const noexcept { return poor_; }
  [[nodiscard]] bool isLost() const noexcept { return lost_; }
  [[nodiscard]] bool onTrial() const noexcept { return trial_left_ > 0; }
  [[nodiscard]] int reverts() const noexcept { return reverts_; }
  [[nodiscard]] const SwitchingParams& params() const noexcept { return params_; }

 private:
  SwitchingParams params_;
  int hits_ = 0;
  int poor_ = 0;
  bool lost_ = false;
  int trial_left_ = 0;      // images the last switch stays provisional
  int switch_n_NN_ = 0;     // n(I_a, I_NN) of the image that switched
  bool recompare_ = false;  // the next update() is the reverting image compared again
  int reverts_ = 0;
};

}  // namespace linenav::map
