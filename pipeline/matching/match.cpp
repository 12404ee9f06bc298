// SPDX-License-Identifier: MIT
// Two-view matching with geometric and topological filters, three-view chaining (match.hpp).
#include "linenav/pipeline/matching/match.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace linenav::matching {

namespace {

constexpr double kPi = std::numbers::pi;

double wrap(double a) {
  while (a >= kPi) a -= 2.0 * kPi;
  while (a < -kPi) a += 2.0 * kPi;
  return a;
}

int hamming(const std::uint8_t* x, const std::uint8_t* y, int bytes) {
  int d = 0;
  int k = 0;
  for (; k + 8 <= bytes; k += 8) {
    std::uint64_t u = 0;
    std::uint64_t v = 0;
    std::memcpy(&u, x + k, 8);
    std::memcpy(&v, y + k, 8);
    d += std::popcount(u ^ v);
  }
  for (; k + 4 <= bytes; k += 4) {
    std::uint32_t u = 0;
    std::uint32_t v = 0;
    std::memcpy(&u, x + k, 4);
    std::memcpy(&v, y + k, 4);
    d += std::popcount(u ^ v);
  }
  for (; k < bytes; ++k) d += std::popcount(static_cast<unsigned>(x[k] ^ y[k]));
  return d;
}

double angleOf(const features::Segment& s) { return std::atan2(s.direction.y, s.direction.x); }

// Side of segment s with respect to the infinite line of segment t: +1 / -1 when both endpoints
// are beyond the margin on the same side, 0 when undecided.
int sideOf(const features::Segment& s, const features::Segment& t, double margin) {
  const double nx = t.direction.y;
  const double ny = -t.direction.x;
  const double da = (s.a.x - t.a.x) * nx + (s.a.y - t.a.y) * ny;
  const double db = (s.b.x - t.a.x) * nx + (s.b.y - t.a.y) * ny;
  if (da > margin && db > margin) return 1;
  if (da < -margin && db < -margin) return -1;
  return 0;
}

// True when no segment of `c` other than `j` is closer to descriptor x than d (ties allowed).
bool nearestIn(const features::Features& c, const std::uint8_t* x, int bytes, int j, int d) {
  for (int k = 0; k < static_cast<int>(c.size()); ++k) {
    if (k != j && hamming(x, c.descriptors.ptr<std::uint8_t>(k), bytes) < d) return false;
  }
  return true;
}

}  // namespace

Match2Options Match2Options::fromConfig(const core::MatchingConfig& c) {
  Match2Options o;
  o.three_view_nearest = c.three_view_nearest;
  return o;
}

void Matcher::match2(const features::Features& a, const features::Features& b, std::vector<Match>& out,
                     std::span<const int> subset_a) {
  out.clear();
  stats_ = {};
  if (a.kind != b.kind || a.descriptors.cols != b.descriptors.cols) {
    throw std::invalid_argument("matching::match2: the two views carry different descriptor kinds");
  }
  if (a.descriptors.rows != static_cast<int>(a.size()) || b.descriptors.rows != static_cast<int>(b.size())) {
    throw std::invalid_argument("matching::match2: descriptor rows do not match the segment count");
  }
  const int nb = static_cast<int>(b.size());
  rows_.clear();
  if (subset_a.empty()) {
    for (int i = 0; i < static_cast<int>(a.size()); ++i) rows_.push_back(i);
  } else {
    for (int i : subset_a) {
      if (i < 0 || i >= static_cast<int>(a.size())) throw std::out_of_range("matching::match2: subset index");
      rows_.push_back(i);
    }
  }
  if (rows_.empty() || nb == 0) return;
  const int bytes = a.descriptors.cols;
  const int max_d = static_cast<int>(options_.max_distance_fraction * 8.0 * bytes);

  // Descriptor candidates: one pass over the distance matrix gives each row's two best and each
  // column's best, so the mutual check costs nothing extra.
  col_best_.assign(static_cast<std::size_t>(nb), -1);
  col_best_d_.assign(static_cast<std::size_t>(nb), std::numeric_limits<int>::max());
  cand_.clear();
  std::vector<Match>& best_per_row = row_best_;
  best_per_row.clear();
  dist_.resize(rows_.size() * 2);
  for (std::size_t r = 0; r < rows_.size(); ++r) {
    const std::uint8_t* x = a.descriptors.ptr<std::uint8_t>(rows_[r]);
    int d1 = std::numeric_limits<int>::max();
    int d2 = std::numeric_limits<int>::max();
    int j1 = -1;
    for (int j = 0; j < nb; ++j) {
      const int d = hamming(x, b.descriptors.ptr<std::uint8_t>(j), bytes);
      if (d < d1) {
        d2 = d1;
        d1 = d;
        j1 = j;
      } else if (d < d2) {
        d2 = d;
      }
      if (d < col_best_d_[static_cast<std::size_t>(j)]) {
        col_best_d_[static_cast<std::size_t>(j)] = d;
        col_best_[static_cast<std::size_t>(j)] = static_cast<int>(r);
      }
    }
    best_per_row.push_back({rows_[r], j1, d1});
    dist_[2 * r] = static_cast<std::uint16_t>(std::min(d1, 65535));
    dist_[2 * r + 1] = static_cast<std::uint16_t>(std::min(d2, 65535));
  }
  for (std::size_t r = 0; r < rows_.size(); ++r) {
    const Match& m = best_per_row[r];
    const int d1 = dist_[2 * r];
    const int d2 = dist_[2 * r + 1];
    if (m.b < 0 || d1 > max_d) continue;
    if (d2 != 65535 && !(d1 < options_.ratio * d2)) continue;
    if (options_.mutual && col_best_[static_cast<std::size_t>(m.b)] != static_cast<int>(r)) continue;
    cand_.push_back(m);
  }
  stats_.descriptor_candidates = static_cast<int>(cand_.size());
  if (cand_.empty()) return;

  // Dominant direction change: peak of a 5-degree histogram smoothed over three bins, refined
  // by the mean of the changes close to it.
  constexpr int kBins = 72;
  std::array<int, kBins> hist{};
  delta_.resize(cand_.size());
  for (std::size_t k = 0; k < cand_.size(); ++k) {
    delta_[k] = wrap(angleOf(b.segments[cand_[k].b]) - angleOf(a.segments[cand_[k].a]));
    const int bin = std::clamp(static_cast<int>((delta_[k] + kPi) / (2.0 * kPi) * kBins), 0, kBins - 1);
    ++hist[bin];
  }
  int peak = 0;
  int peak_votes = -1;
  for (int k = 0; k < kBins; ++k) {
    const int votes = hist[(k + kBins - 1) % kBins] + hist[k] + hist[(k + 1) % kBins];
    if (votes > peak_votes) {
      peak_votes = votes;
      peak = k;
    }
  }
  const double centre = -kPi + (peak + 0.5) * 2.0 * kPi / kBins;
  double sum = 0.0;
  int used = 0;
  for (double d : delta_) {
    const double off = wrap(d - centre);
    if (std::abs(off) <= 1.5 * 2.0 * kPi / kBins) {
      sum += off;
      ++used;
    }
  }
  const double dominant = wrap(centre + (used > 0 ? sum / used : 0.0));
  stats_.dominant_rotation = dominant;

  std::size_t kept = 0;
  for (std::size_t k = 0; k < cand_.size(); ++k) {
    const features::Segment& sa = a.segments[cand_[k].a];
    const features::Segment& sb = b.segments[cand_[k].b];
    if (std::abs(wrap(delta_[k] - dominant)) > options_.rotation_tolerance) continue;
    if (std::min(sa.length, sb.length) < options_.min_length_ratio * std::max(sa.length, sb.length)) continue;
    const cv::Point2f da = sa.direction;
    const cv::Point2f na(da.y, -da.x);
    const double t0 = (sb.a - sa.a).dot(da);
    const double t1 = (sb.b - sa.a).dot(da);
    const double overlap = std::min<double>(sa.length, std::max(t0, t1)) - std::max(0.0, std::min(t0, t1));
    if (-overlap > options_.max_gap_px) continue;
    const cv::Point2f mid = (sb.a + sb.b) * 0.5F;
    if (std::abs((mid - sa.a).dot(na)) > options_.max_offset_px) continue;
    cand_[kept++] = cand_[k];
  }
  cand_.resize(kept);
  stats_.after_geometry = static_cast<int>(kept);

  if (options_.topological && cand_.size() >= 3) {
    const std::size_t n = cand_.size();
    bad_.assign(n * n, 0);
    bad_count_.assign(n, 0);
    delta_.resize(2 * n);
    for (std::size_t k = 0; k < n; ++k) {
      delta_[2 * k] = angleOf(a.segments[cand_[k].a]);
      delta_[2 * k + 1] = angleOf(b.segments[cand_[k].b]);
    }
    const double margin = options_.side_margin_px;
    for (std::size_t k = 0; k < n; ++k) {
      const features::Segment& ak = a.segments[cand_[k].a];
      const features::Segment& bk = b.segments[cand_[k].b];
      for (std::size_t m = k + 1; m < n; ++m) {
        const features::Segment& am = a.segments[cand_[m].a];
        const features::Segment& bm = b.segments[cand_[m].b];
        bool bad = std::abs(wrap((delta_[2 * k] - delta_[2 * m]) - (delta_[2 * k + 1] - delta_[2 * m + 1]))) >
                   options_.pair_angle_tolerance;
        if (!bad) {
          const int s1 = sideOf(am, ak, margin);
          const int s2 = sideOf(bm, bk, margin);
          const int s3 = sideOf(ak, am, margin);
          const int s4 = sideOf(bk, bm, margin);
          bad = (s1 * s2 < 0) || (s3 * s4 < 0);
        }
        if (bad) {
          bad_[k * n + m] = bad_[m * n + k] = 1;
          ++bad_count_[k];
          ++bad_count_[m];
        }
      }
    }
    alive_.assign(n, 1);
    std::size_t alive = n;
    while (alive > 2) {
      std::size_t worst = n;
      int worst_count = -1;
      for (std::size_t k = 0; k < n; ++k) {
        if (alive_[k] && bad_count_[k] > worst_count) {
          worst_count = bad_count_[k];
          worst = k;
        }
      }
      const double consistency = 1.0 - static_cast<double>(worst_count) / static_cast<double>(alive - 1);
      if (consistency >= options_.min_consistency) break;
      alive_[worst] = 0;
      --alive;
      for (std::size_t m = 0; m < n; ++m) {
        if (bad_[worst * n + m]) --bad_count_[m];
      }
    }
    std::size_t w = 0;
    for (std::size_t k = 0; k < n; ++k) {
      if (alive_[k]) cand_[w++] = cand_[k];
    }
    cand_.resize(w);
  }
  stats_.after_topology = static_cast<int>(cand_.size());
  out.assign(cand_.begin(), cand_.end());
}

void Matcher::match3(const features::Features& a, const features::Features& b, const features::Features& c,
                     std::vector<TripletMatch>& out) {
  out.clear();
  match2(a, b, ab_);
  ab_rotation_ = stats_.dominant_rotation;
  subset_.clear();
  for (const Match& m : ab_) subset_.push_back(m.a);
  if (subset_.empty()) return;
  match2(a, c, ac_, subset_);
  // Both lists are in increasing order of a (rows are visited in order). A triplet also has to
  // close the loop: the b and c segments must look alike (descriptor distance within the cap,
  // and with three_view_nearest no other segment of c closer to b) and turn by the difference
  // of the two dominant rotations.
  const int bytes = a.descriptors.cols;
  const int max_d = static_cast<int>(options_.max_distance_fraction * 8.0 * bytes);
  const double rot_ab = ab_rotation_;
  const double rot_ac = stats_.dominant_rotation;
  std::size_t j = 0;
  for (const Match& m : ab_) {
    while (j < ac_.size() && ac_[j].a < m.a) ++j;
    if (j >= ac_.size() || ac_[j].a != m.a) continue;
    const int c_idx = ac_[j].b;
    const std::uint8_t* x_b = b.descriptors.ptr<std::uint8_t>(m.b);
    const int d_bc = hamming(x_b, c.descriptors.ptr<std::uint8_t>(c_idx), bytes);
    if (d_bc > max_d) continue;
    if (options_.three_view_nearest && !nearestIn(c, x_b, bytes, c_idx, d_bc)) continue;
    const double turn = wrap(angleOf(c.segments[c_idx]) - angleOf(b.segments[m.b]));
    if (std::abs(wrap(turn - (rot_ac - rot_ab))) > options_.rotation_tolerance) continue;
    out.push_back({m.a, m.b, c_idx});
  }
}

std::vector<Match> match2(const features::Features& a, const features::Features& b, const Match2Options& options) {
  Matcher m(options);
  std::vector<Match> out;
  m.match2(a, b, out);
  return out;
}

std::vector<TripletMatch> match3(const features::Features& a, const features::Features& b,
                                 const features::Features& c, const Match2Options& options) {
  Matcher m(options);
  std::vector<TripletMatch> out;
  m.match3(a, b, c, out);
  return out;
}

namespace {

constexpr double kSamePlacePx = 3.0;  // a rival this close to the chosen line is the same line

// match2's geometric tests for sb (second view) as the match of sa (first view).
bool plausiblePair(const features::Segment& sa, const features::Segment& sb, double dominant, const Match2Options& o) {
  if (std::abs(wrap(wrap(angleOf(sb) - angleOf(sa)) - dominant)) > o.rotation_tolerance) return false;
  if (std::min(sa.length, sb.length) < o.min_length_ratio * std::max(sa.length, sb.length)) return false;
  const cv::Point2f da = sa.direction;
  const cv::Point2f na(da.y, -da.x);
  const double t0 = (sb.a - sa.a).dot(da);
  const double t1 = (sb.b - sa.a).dot(da);
  const double overlap = std::min<double>(sa.length, std::max(t0, t1)) - std::max(0.0, std::min(t0, t1));
  if (-overlap > o.max_gap_px) return false;
  const cv::Point2f mid = (sb.a + sb.b) * 0.5F;
  return std::abs((mid - sa.a).dot(na)) <= o.max_offset_px;
}

// s lies on t's line (midpoint within kSamePlacePx) and runs along it.
bool samePlace(const features::Segment& s, const features::Segment& t, double angle_tolerance) {
  if (std::abs(wrap(angleOf(s) - angleOf(t))) > angle_tolerance) return false;
  const cv::Point2f n(t.direction.y, -t.direction.x);
  const cv::Point2f mid = (s.a + s.b) * 0.5F;
  return std::abs((mid - t.a).dot(n)) <= kSamePlacePx;
}

// The pair (sa, sb) agrees with match2's pairwise (topological) test against the other
// matches `context` (all but `skip`): the angle between two lines and the side of one with
// respect to the other are kept for at least min_consistency of them.
bool consistentWith(const features::Features& a, const features::Features& b, const features::Segment& sa,
                    const features::Segment& sb, std::span<const Match> context, std::size_t skip,
                    const Match2Options& o) {
  if (!o.topological) return true;
  int bad = 0;
  int pairs = 0;
  const double angle_a = angleOf(sa);
  const double angle_b = angleOf(sb);
  for (std::size_t i = 0; i < context.size(); ++i) {
    if (i == skip) continue;
    const features::Segment& ao = a.segments[static_cast<std::size_t>(context[i].a)];
    const features::Segment& bo = b.segments[static_cast<std::size_t>(context[i].b)];
    ++pairs;
    bool conflict = std::abs(wrap((angle_a - angleOf(ao)) - (angle_b - angleOf(bo)))) > o.pair_angle_tolerance;
    if (!conflict) {
      conflict = sideOf(ao, sa, o.side_margin_px) * sideOf(bo, sb, o.side_margin_px) < 0 ||
                 sideOf(sa, ao, o.side_margin_px) * sideOf(sb, bo, o.side_margin_px) < 0;
    }
    bad += conflict ? 1 : 0;
  }
  return pairs == 0 || 1.0 - static_cast<double>(bad) / pairs >= o.min_consistency;
}

}  // namespace

int dropAmbiguous(const features::Features& a, const features::Features& b, std::vector<Match>& matches,
                  double dominant_rotation, const Match2Options& options, double ratio) {
  if (!(ratio > 0.0) || matches.empty()) return 0;
  if (a.kind != b.kind || a.descriptors.cols != b.descriptors.cols) {
    throw std::invalid_argument("matching::dropAmbiguous: the two views carry different descriptor kinds");
  }
  const int bytes = a.descriptors.cols;
  const double same_angle = 0.5 * options.rotation_tolerance;
  // Decided on the whole list before any is removed: the others are each one's context.
  thread_local std::vector<std::uint8_t> ambiguous;
  ambiguous.assign(matches.size(), 0);
  for (std::size_t i = 0; i < matches.size(); ++i) {
    const Match& m = matches[i];
    const features::Segment& sa = a.segments.at(static_cast<std::size_t>(m.a));
    const features::Segment& sb = b.segments.at(static_cast<std::size_t>(m.b));
    const std::uint8_t* xa = a.descriptors.ptr<std::uint8_t>(m.a);
    const std::uint8_t* xb = b.descriptors.ptr<std::uint8_t>(m.b);
    // A rival's distance d' must satisfy d >= ratio * d', i.e. d' <= d / ratio.
    const double cap = static_cast<double>(m.distance) / ratio;
    bool rival = false;
    for (int k = 0; k < static_cast<int>(b.size()) && !rival; ++k) {
      if (k == m.b || hamming(xa, b.descriptors.ptr<std::uint8_t>(k), bytes) > cap) continue;
      const features::Segment& sk = b.segments[static_cast<std::size_t>(k)];
      rival = plausiblePair(sa, sk, dominant_rotation, options) && !samePlace(sk, sb, same_angle) &&
              consistentWith(a, b, sa, sk, matches, i, options);
    }
    for (int k = 0; k < static_cast<int>(a.size()) && !rival; ++k) {
      if (k == m.a || hamming(a.descriptors.ptr<std::uint8_t>(k), xb, bytes) > cap) continue;
      const features::Segment& sk = a.segments[static_cast<std::size_t>(k)];
      rival = plausiblePair(sk, sb, dominant_rotation, options) && !samePlace(sk, sa, same_angle) &&
              consistentWith(a, b, sk, sb, matches, i, options);
    }
    ambiguous[i] = rival ? 1 : 0;
  }
  std::size_t kept = 0;
  for (std::size_t i = 0; i < matches.size(); ++i) {
    if (!ambiguous[i]) matches[kept++] = matches[i];
  }
  const int dropped = static_cast<int>(matches.size() - kept);
  matches.resize(kept);
  return dropped;
}

std::vector<LineTriplet> lineTriplets(const features::Features& v1, const features::Features& v2,
                                      const features::Features& v3, std::span<const TripletMatch> triplets) {
  std::vector<LineTriplet> out;
  out.reserve(triplets.size());
  auto vec = [](const cv::Vec3d& l) { return Eigen::Vector3d(l[0], l[1], l[2]); };
  for (const TripletMatch& t : triplets) {
    const features::Segment& s1 = v1.segments.at(static_cast<std::size_t>(t.a));
    const features::Segment& s2 = v2.segments.at(static_cast<std::size_t>(t.b));
    const features::Segment& s3 = v3.segments.at(static_cast<std::size_t>(t.c));
    auto p = [](const cv::Point2d& q) { return Eigen::Vector2d(q.x, q.y); };
    out.push_back({vec(s1.l), vec(s2.l), vec(s3.l), p(s1.an), p(s1.bn), p(s2.an), p(s2.bn), p(s3.an), p(s3.bn)});
  }
  return out;
}

}  // namespace linenav::matching
