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
// must stop (the paper stops there rather than drive out of the mapped environment).
//
// Lost: a frame is poor when even its best two-view count, max(n(I_P, I_a), n(I_a, I_N),
// n(I_a, I_NN)), is below min_matches; lost_after_frames poor frames in a row mean the robot
// no longer knows where it is. `lost` is latched until reset() (after initial localization
// ran again), so a lucky frame cannot restart a robot that was told to stop.
//
// Precedence within one frame: end of map, then lost, then switch.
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
};

[[nodiscard]] const char* toString(SwitchDecision d) noexcept;

struct SwitchingParams {
  int consecutive = 2;         // images in a row that must satisfy C1 or C2 (the paper: 2)
  int min_matches = 8;         // a frame whose best two-view count is below this is poor
  int lost_after_frames = 10;  // this many poor frames in a row = lost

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
  [[nodiscard]] const SwitchingParams& params() const noexcept { return params_; }

 private:
  SwitchingParams params_;
  int hits_ = 0;
  int poor_ = 0;
  bool lost_ = false;
};

}  // namespace linenav::map
