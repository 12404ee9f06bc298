// SPDX-License-Identifier: MIT
// Key image selection (Sec. II-C, Fig. 1); see key_image_selector.hpp.
#include "linenav/pipeline/map/key_image_selector.hpp"

#include <algorithm>

namespace linenav::map {

const char* toString(KeyReason r) noexcept {
  switch (r) {
    case KeyReason::first: return "first";
    case KeyReason::few_matches: return "few three-view matches";
    case KeyReason::low_inlier_ratio: return "low inlier ratio";
    case KeyReason::last: return "last";
  }
  return "unknown";
}

KeyImageSelector::KeyImageSelector(SelectorParams params) : params_(params), matcher_(params.match) {}

void KeyImageSelector::trackInto(const features::Features& target, std::span<const int> subset,
                                 std::vector<matching::Match>& out) {
  matcher_.match2(key_->features, target, out, subset);
}

std::optional<SelectedKey> KeyImageSelector::feed(MapFrame frame) {
  ++frames_;
  stats_ = {};
  if (!key_) {
    key_ = std::move(frame);
    prev_.reset();
    m_kcp_.clear();
    return SelectedKey{*key_, KeyReason::first, 0, 0.0};
  }
  if (!prev_) {
    // The first frame after I_k: {M_kcp} is the full two-view match.
    trackInto(frame.features, {}, m_kcp_);
    prev_ = std::move(frame);
    stats_.tracked = static_cast<int>(m_kcp_.size());
    key_shared_ = stats_.tracked;
    return std::nullopt;
  }

  // {M_kcc}: only the lines of I_k present in {M_kcp} are matched with I_c.
  subset_.clear();
  prev_of_key_.assign(key_->features.size(), -1);
  for (const matching::Match& m : m_kcp_) {
    subset_.push_back(m.a);
    prev_of_key_[static_cast<std::size_t>(m.a)] = m.b;
  }
  stats_.tracked = static_cast<int>(m_kcp_.size());
  stats_.checked = true;
  if (subset_.empty()) {
    m_kcc_.clear();
  } else {
    trackInto(frame.features, subset_, m_kcc_);
  }
  triplets_.clear();
  for (const matching::Match& m : m_kcc_) {
    const int b = prev_of_key_[static_cast<std::size_t>(m.a)];
    if (b >= 0) triplets_.push_back({m.a, b, m.b});
  }
  stats_.three_view = static_cast<int>(triplets_.size());

  bool low_ratio = false;
  constexpr int kTrifocalMinimum = 13;  // lines for a linear trifocal tensor
  const bool few = stats_.three_view < kTrifocalMinimum ||
                   (stats_.three_view < params_.min_three_view_matches &&
                    (params_.min_three_view_fraction <= 0.0 ||
                     stats_.three_view < params_.min_three_view_fraction * key_shared_));
  if (!few && !triplets_.empty()) {
    motion_.clear();
    for (const matching::TripletMatch& t : triplets_) {
      const features::Segment& k = key_->features.segments[static_cast<std::size_t>(t.a)];
      const features::Segment& c = frame.features.segments[static_cast<std::size_t>(t.c)];
      motion_.push_back(cv::norm(0.5 * (k.a + k.b) - 0.5 * (c.a + c.b)));
    }
    std::nth_element(motion_.begin(), motion_.begin() + static_cast<std::ptrdiff_t>(motion_.size() / 2), motion_.end());
    stats_.motion_px = motion_[motion_.size() / 2];
  }
  if (!few && !triplets_.empty() && stats_.motion_px < params_.min_motion_px) {
    stats_.inliers = stats_.three_view;
    stats_.inlier_ratio = 1.0;
  } else if (!few) {
    line_triplets_ = matching::lineTriplets(key_->features, prev_->features, frame.features, triplets_);
    const auto ransac = matching::ransacTrifocal(line_triplets_, params_.ransac);
    if (ransac) {
      stats_.inliers = static_cast<int>(ransac->inlier_count);
      stats_.inlier_ratio = ransac->inlier_ratio;
    }
    low_ratio = stats_.inlier_ratio < params_.min_inlier_ratio;
  }

  if (few || low_ratio) {
    // I_c-1 becomes the key image I_k and I_c the new I_c-1.
    key_ = std::move(prev_);
    prev_ = std::move(frame);
    trackInto(prev_->features, {}, m_kcp_);
    key_shared_ = static_cast<int>(m_kcp_.size());
    return SelectedKey{*key_, few ? KeyReason::few_matches : KeyReason::low_inlier_ratio, stats_.three_view,
                       stats_.inlier_ratio};
  }
  if (params_.rematch_key_lines) {
    // All lines of I_k matched with I_c (the new I_c-1), see the header.
    trackInto(frame.features, {}, m_kcp_);
  } else {
    // {M_kcc} becomes {M_kcp}.
    std::swap(m_kcp_, m_kcc_);
  }
  prev_ = std::move(frame);
  return std::nullopt;
}

std::optional<SelectedKey> KeyImageSelector::finish() {
  if (!prev_) return std::nullopt;
  SelectedKey last{std::move(*prev_), KeyReason::last, 0, 0.0};
  prev_.reset();
  key_.reset();
  return last;
}

std::vector<SelectedKey> selectKeyImages(std::vector<MapFrame> frames, const SelectorParams& params) {
  KeyImageSelector selector(params);
  std::vector<SelectedKey> keys;
  for (MapFrame& f : frames) {
    if (auto k = selector.feed(std::move(f))) keys.push_back(std::move(*k));
  }
  if (auto k = selector.finish()) keys.push_back(std::move(*k));
  return keys;
}

}  // namespace linenav::map
