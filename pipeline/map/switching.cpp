// SPDX-License-Identifier: MIT
// See switching.hpp.
#include "linenav/pipeline/map/switching.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace linenav::map {
namespace {

void requireCount(int value, const char* name) {
  if (value < 0) {
    throw std::invalid_argument(std::string("MatchCounts: ") + name + " = " + std::to_string(value) + ": must be >= 0");
  }
}

}  // namespace

const char* toString(SwitchDecision d) noexcept {
  switch (d) {
    case SwitchDecision::stay:
      return "stay";
    case SwitchDecision::switch_next:
      return "switch_next";
    case SwitchDecision::end_of_map:
      return "end_of_map";
    case SwitchDecision::lost:
      return "lost";
    case SwitchDecision::revert:
      return "revert";
  }
  return "unknown";
}

SwitchingParams SwitchingParams::fromConfig(const core::NavigationConfig& c) noexcept {
  SwitchingParams p;
  p.min_matches = c.min_matches;
  p.lost_after_frames = c.lost_after_frames;
  p.end_at_last_key = !c.end_approach || c.end_slow_m <= 0.0;
  p.trial_frames = c.switch_trial_frames;
  return p;
}

bool criterion1(const MatchCounts& n) noexcept {
  return n.n_a_N_NN > n.n_P_a_N;
}

bool criterion2(const MatchCounts& n) noexcept {
  return n.n_a_NN > n.n_a_N && n.n_a_NN > n.n_P_a;
}

KeySwitcher::KeySwitcher(SwitchingParams params) : params_(params) {
  if (params_.consecutive < 1) {
    throw std::invalid_argument("SwitchingParams: consecutive = " + std::to_string(params_.consecutive) +
                                ": must be >= 1");
  }
  if (params_.min_matches < 0) {
    throw std::invalid_argument("SwitchingParams: min_matches = " + std::to_string(params_.min_matches) +
                                ": must be >= 0");
  }
  if (params_.lost_after_frames < 1) {
    throw std::invalid_argument("SwitchingParams: lost_after_frames = " + std::to_string(params_.lost_after_frames) +
                                ": must be >= 1");
  }
  if (params_.trial_frames < 0) {
    throw std::invalid_argument("SwitchingParams: trial_frames = " + std::to_string(params_.trial_frames) +
                                ": must be >= 0");
  }
  if (!(params_.collapse_ratio > 0.0 && params_.collapse_ratio <= 1.0)) {
    throw std::invalid_argument("SwitchingParams: collapse_ratio = " + std::to_string(params_.collapse_ratio) +
                                ": must be in (0, 1]");
  }
}

SwitchDecision KeySwitcher::update(const MatchCounts& n) {
  requireCount(n.n_a_N_NN, "n_a_N_NN");
  requireCount(n.n_P_a_N, "n_P_a_N");
  requireCount(n.n_a_NN, "n_a_NN");
  requireCount(n.n_a_N, "n_a_N");
  requireCount(n.n_P_a, "n_P_a");

  if (recompare_) {
    // The image that reverted a switch, compared again with the old key images.
    recompare_ = false;
    return lost_ ? SwitchDecision::lost : SwitchDecision::stay;
  }
  if (!n.has_NN && params_.end_at_last_key) {
    hits_ = 0;
    return SwitchDecision::end_of_map;
  }

  const int best = std::max({n.n_P_a, n.n_a_N, n.n_a_NN});
  poor_ = best < params_.min_matches ? poor_ + 1 : 0;
  if (poor_ >= params_.lost_after_frames) lost_ = true;
  if (lost_) {
    hits_ = 0;
    trial_left_ = 0;
    return SwitchDecision::lost;
  }

  if (trial_left_ > 0) {
    --trial_left_;
    if (n.n_a_N < params_.collapse_ratio * switch_n_NN_ && n.n_P_a > n.n_a_N) {
      trial_left_ = 0;
      hits_ = 0;
      recompare_ = true;
      ++reverts_;
      return SwitchDecision::revert;
    }
    if (n.n_a_N >= n.n_P_a) trial_left_ = 0;  // the new I_N matches as well as the old: trusted
  }

  if (!n.has_NN) {
    // The last key image is I_N: nothing to switch to; the caller ends the route.
    hits_ = 0;
    return SwitchDecision::stay;
  }
  hits_ = (criterion1(n) || criterion2(n)) ? hits_ + 1 : 0;
  if (hits_ >= params_.consecutive) {
    hits_ = 0;
    trial_left_ = params_.trial_frames;
    switch_n_NN_ = n.n_a_NN;
    return SwitchDecision::switch_next;
  }
  return SwitchDecision::stay;
}

void KeySwitcher::reset() noexcept {
  hits_ = 0;
  poor_ = 0;
  lost_ = false;
  trial_left_ = 0;
  switch_n_NN_ = 0;
  recompare_ = false;
}

}  // namespace linenav::map
