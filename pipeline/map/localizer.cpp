// SPDX-License-Identifier: MIT
// Initial and successive localization (Sec. II-D); see localizer.hpp.
#include "linenav/pipeline/map/localizer.hpp"

#include <algorithm>
#include <stdexcept>

namespace linenav::map {

Localizer::Localizer(const Map& map, LocalizerParams params)
    : map_(map), params_(params), matcher_(params.match), switcher_(params.switching) {
  if (map.size() < 2) {
    throw std::invalid_argument("localizer: the map has " + std::to_string(map.size()) +
                                " key image(s); navigation needs at least two");
  }
}

InitialResult Localizer::initial(const features::Features& I_a) {
  return initialWithin(I_a, 0, static_cast<int>(map_.size()) - 1);
}

InitialResult Localizer::initialWithin(const features::Features& I_a, int first, int last) {
  if (first > last) {
    throw std::invalid_argument("localizer: key image range " + std::to_string(first) + ".." + std::to_string(last) +
                                " is empty");
  }
  InitialResult r;
  const int n = static_cast<int>(map_.size());
  initial_counts_.assign(static_cast<std::size_t>(n), 0);
  for (int k = std::max(first, 0); k <= std::min(last, n - 1); ++k) {
    match2(I_a, k, scratch_);
    initial_counts_[static_cast<std::size_t>(k)] = static_cast<int>(scratch_.size());
    // Ties go to the earlier key image: the robot is assumed not to have passed it.
    if (r.best < 0 || initial_counts_[static_cast<std::size_t>(k)] > r.best_matches) {
      r.best = k;
      r.best_matches = initial_counts_[static_cast<std::size_t>(k)];
    }
  }
  if (r.best_matches < params_.min_matches) return r;
  int second = -1;
  for (int nb : map_.neighbours(r.best)) {
    const int c = initial_counts_[static_cast<std::size_t>(nb)];
    if (second < 0 || c > r.second_matches) {
      second = nb;
      r.second_matches = c;
    }
  }
  if (second < 0) return r;
  // In teach order: the earlier of the two is I_P.
  bool second_is_next = map_.previous(second) == r.best;
  const int prev = map_.previous(r.best);
  const int next = map_.next(r.best);
  if (params_.segment_check && prev >= 0 && next >= 0 && prev >= first && next <= last) {
    // Which side of I_k: the segment whose two key images share more lines of I_a.
    match2(I_a, r.best, m_aN_);
    in_P_.assign(I_a.size(), -1);  // here: I_a segment -> matched I_k segment
    for (const matching::Match& m : m_aN_) in_P_[static_cast<std::size_t>(m.a)] = m.b;
    const int before = linesAlsoIn(I_a, prev);
    const int after = linesAlsoIn(I_a, next);
    if (before != after) {
      second_is_next = after > before;
      second = second_is_next ? next : prev;
      r.second_matches = initial_counts_[static_cast<std::size_t>(second)];
    }
  }
  r.placement.I_P = second_is_next ? r.best : second;
  r.placement.I_N = second_is_next ? second : r.best;
  r.placement.I_NN = map_.next(r.placement.I_N);
  r.ok = true;
  return r;
}

void Localizer::match2(const features::Features& I_a, int k, std::vector<matching::Match>& out) {
  const features::Features& key = map_.key(k).features;
  matcher_.match2(I_a, key, out);
  if (params_.ambiguity_ratio > 0.0) {
    ambiguous_ += matching::dropAmbiguous(I_a, key, out, matcher_.stats().dominant_rotation, matcher_.options(),
                                          params_.ambiguity_ratio);
  }
}

int Localizer::linesAlsoIn(const features::Features& I_a, int k) {
  match2(I_a, k, m_aP_);
  int n = 0;
  for (const matching::Match& m : m_aP_) n += in_P_[static_cast<std::size_t>(m.a)] >= 0 ? 1 : 0;
  return n;
}

void Localizer::place(const Placement& p) {
  placement_ = p;
  previous_ = {};
  switcher_.reset();
}

SuccessiveResult Localizer::successive(const features::Features& I_a) {
  SuccessiveResult r;
  r.used = placement_;
  const Placement& p = placement_;
  if (!p.valid()) throw std::logic_error("localizer: successive() before the robot was placed");

  ambiguous_ = 0;
  match2(I_a, p.I_P, m_aP_);
  match2(I_a, p.I_N, m_aN_);
  if (p.I_NN >= 0) {
    match2(I_a, p.I_NN, m_aNN_);
  } else {
    m_aNN_.clear();
  }

  in_P_.assign(I_a.size(), -1);
  in_NN_.assign(I_a.size(), -1);
  for (const matching::Match& m : m_aP_) in_P_[static_cast<std::size_t>(m.a)] = m.b;
  for (const matching::Match& m : m_aNN_) in_NN_[static_cast<std::size_t>(m.a)] = m.b;
  triplets_.clear();
  int n_P_a_N = 0;
  for (const matching::Match& m : m_aN_) {
    const int nn = in_NN_[static_cast<std::size_t>(m.a)];
    if (in_P_[static_cast<std::size_t>(m.a)] >= 0) ++n_P_a_N;
    if (nn >= 0) triplets_.push_back({m.a, m.b, nn});
  }

  r.counts.n_P_a = static_cast<int>(m_aP_.size());
  r.counts.n_a_N = static_cast<int>(m_aN_.size());
  r.counts.n_a_NN = static_cast<int>(m_aNN_.size());
  r.counts.n_a_N_NN = static_cast<int>(triplets_.size());
  r.counts.n_P_a_N = n_P_a_N;
  r.counts.has_NN = p.I_NN >= 0;
  r.ambiguous = ambiguous_;
  r.decision = switcher_.update(r.counts);
  if (r.decision == SwitchDecision::revert) {
    if (!previous_.valid()) {
      // Nothing to take back (placed since): the switcher's second look at this image.
      (void)switcher_.update(r.counts);
      r.decision = SwitchDecision::stay;
      return r;
    }
    // The switch is taken back; this image is compared again with the key images before it.
    placement_ = previous_;
    previous_ = {};
    SuccessiveResult again = successive(I_a);
    again.decision = SwitchDecision::revert;
    again.reverted = true;
    return again;
  }
  if (r.decision == SwitchDecision::switch_next) {
    previous_ = p;
    // I_N becomes I_P, I_NN becomes I_N, the key image after I_NN becomes I_NN.
    placement_.I_P = p.I_N;
    placement_.I_N = p.I_NN;
    placement_.I_NN = map_.next(placement_.I_N);
  }
  return r;
}

}  // namespace linenav::map
