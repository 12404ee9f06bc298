// SPDX-License-Identifier: MIT
// matching::dropAmbiguous (issue 19 point 3) on crafted views: a row of five look-alike
// vertical edges (a locker row: descriptors a few bits apart, 80 px apart in the image) among
// unique lines. match2's ratio test lets the look-alikes through (each is nearest to its own
// edge by a small margin); the ambiguity measure removes them and keeps the unique lines, a
// double edge of one line (two segments 2 px apart, as alike as the lockers) and a match
// whose look-alikes are not plausible in position (turned by 90 deg).
#include <gtest/gtest.h>

#include <random>
#include <set>

#include "linenav/pipeline/features/line_geometry.hpp"
#include "linenav/pipeline/matching/match.hpp"

namespace linenav::matching {
namespace {

core::Intrinsics intrinsics() {
  core::Intrinsics K;
  K.width = 640;
  K.height = 480;
  K.fx = K.fy = 500.0;
  K.cx = 319.5;
  K.cy = 239.5;
  return K;
}

struct Views {
  features::Features a;
  features::Features b;
  std::set<int> lookalikes_in_a;  // segment indices of a
};

// Flips `bits` distinct bits of row r (from bit `first` on).
void flip(cv::Mat& d, int r, int first, int bits) {
  for (int k = 0; k < bits; ++k) {
    const int bit = first + k;
    d.at<std::uint8_t>(r, bit / 8) ^= static_cast<std::uint8_t>(1U << (bit % 8));
  }
}

Views makeViews() {
  const core::Intrinsics K = intrinsics();
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> byte(0, 255);
  Views v;
  std::vector<features::Segment> sa;
  std::vector<features::Segment> sb;
  std::vector<std::vector<std::uint8_t>> da;
  std::vector<std::vector<std::uint8_t>> db;
  const int bytes = 32;
  auto random_row = [&] {
    std::vector<std::uint8_t> r(bytes);
    for (auto& x : r) x = static_cast<std::uint8_t>(byte(rng));
    return r;
  };
  const float shift = 6.0F;  // the view moved 6 px right between a and b
  // The second view sees every descriptor with the same 8 bits of noise (bits 100..107).
  const auto seen = [&](std::vector<std::uint8_t> d) {
    cv::Mat row(1, bytes, CV_8U, d.data());
    flip(row, 0, 100, 8);
    return d;
  };
  // Unique lines: vertical and horizontal, each its own random descriptor.
  for (int i = 0; i < 10; ++i) {
    const float x = 30.0F + 60.0F * static_cast<float>(i);
    const bool vertical = i % 2 == 0;
    const cv::Point2f p0 = vertical ? cv::Point2f(x, 40.0F) : cv::Point2f(x, 420.0F + 4.0F * static_cast<float>(i));
    const cv::Point2f p1 =
        vertical ? cv::Point2f(x, 150.0F) : cv::Point2f(x + 50.0F, 420.0F + 4.0F * static_cast<float>(i));
    sa.push_back(features::makeSegment(p0, p1, K));
    sb.push_back(features::makeSegment(p0 + cv::Point2f(shift, 0), p1 + cv::Point2f(shift, 0), K));
    const auto d = random_row();
    da.push_back(d);
    db.push_back(seen(d));
  }
  // The locker row: five edges 80 px apart, one base descriptor, each edge one bit off it
  // (bit 10 + j): d(a_j, b_j) = 8 and d(a_j, b_k) = 10, a ratio of 0.8 that passes match2's
  // 0.85 but is no clear margin.
  const auto base = random_row();
  for (int j = 0; j < 5; ++j) {
    const float x = 150.0F + 80.0F * static_cast<float>(j);
    v.lookalikes_in_a.insert(static_cast<int>(sa.size()));
    sa.push_back(features::makeSegment({x, 200.0F}, {x, 380.0F}, K));
    sb.push_back(features::makeSegment({x + shift, 200.0F}, {x + shift, 380.0F}, K));
    std::vector<std::uint8_t> d = base;
    cv::Mat row(1, bytes, CV_8U, d.data());
    flip(row, 0, 10 + j, 1);
    da.push_back(d);
    db.push_back(seen(d));
  }
  // A double edge: two segments 2 px apart whose descriptors are two bits apart (bits 50,
  // 51): as close in descriptor as the lockers, but at the same place.
  for (int j = 0; j < 2; ++j) {
    const float x = 600.0F + 2.0F * static_cast<float>(j);
    sa.push_back(features::makeSegment({x, 250.0F}, {x, 400.0F}, K));
    sb.push_back(features::makeSegment({x + shift, 250.0F}, {x + shift, 400.0F}, K));
  }
  {
    const auto d = random_row();
    std::vector<std::uint8_t> d2 = d;
    cv::Mat row(1, bytes, CV_8U, d2.data());
    flip(row, 0, 50, 2);
    da.push_back(d);
    da.push_back(d2);
    db.push_back(seen(d));
    db.push_back(seen(d2));
  }
  auto pack = [&](std::vector<features::Segment>& segs, std::vector<std::vector<std::uint8_t>>& rows) {
    features::Features f;
    f.kind = features::DescriptorKind::FastLbd;
    f.width = K.width;
    f.height = K.height;
    f.segments = segs;
    f.descriptors.create(static_cast<int>(rows.size()), bytes, CV_8U);
    for (std::size_t r = 0; r < rows.size(); ++r) {
      std::copy(rows[r].begin(), rows[r].end(), f.descriptors.ptr<std::uint8_t>(static_cast<int>(r)));
    }
    return f;
  };
  v.a = pack(sa, da);
  v.b = pack(sb, db);
  return v;
}

TEST(Ambiguity, LookAlikesAsPlausibleInPositionDoNotVoteUniqueLinesDo) {
  const Views v = makeViews();
  Matcher m;
  std::vector<Match> matches;
  m.match2(v.a, v.b, matches);
  int lookalikes = 0;
  for (const Match& x : matches) lookalikes += v.lookalikes_in_a.count(x.a) ? 1 : 0;
  ASSERT_GE(lookalikes, 3) << "the ratio test must let the look-alikes through for this test to mean anything";
  const std::size_t before = matches.size();
  const int dropped = dropAmbiguous(v.a, v.b, matches, m.stats().dominant_rotation, m.options(), 0.8);
  EXPECT_EQ(dropped, static_cast<int>(before - matches.size()));
  for (const Match& x : matches) {
    EXPECT_EQ(v.lookalikes_in_a.count(x.a), 0U) << "look-alike " << x.a << " still votes";
  }
  EXPECT_EQ(dropped, lookalikes);
  // Every unique line and both segments of the double edge are kept.
  EXPECT_EQ(matches.size(), 12U);
}

TEST(Ambiguity, ARatioOfZeroKeepsEveryMatch) {
  const Views v = makeViews();
  Matcher m;
  std::vector<Match> matches;
  m.match2(v.a, v.b, matches);
  const std::size_t before = matches.size();
  EXPECT_EQ(dropAmbiguous(v.a, v.b, matches, m.stats().dominant_rotation, m.options(), 0.0), 0);
  EXPECT_EQ(matches.size(), before);
}

TEST(Ambiguity, ALookAlikeInAnImplausiblePositionIsNoRival) {
  const Views v = makeViews();
  // The locker row's edges made horizontal in both views except the first: a look-alike
  // turned by 90 deg fails the direction test and rivals nothing.
  features::Features a = v.a;
  features::Features b = v.b;
  const core::Intrinsics K = intrinsics();
  const int first = *v.lookalikes_in_a.begin();
  for (int i : v.lookalikes_in_a) {
    if (i == first) continue;
    for (features::Features* f : {&a, &b}) {
      const features::Segment& s = f->segments[static_cast<std::size_t>(i)];
      f->segments[static_cast<std::size_t>(i)] = features::makeSegment(s.a, s.a + cv::Point2f(180.0F, 0.0F), K);
    }
  }
  std::vector<Match> matches{{first, first, 8}};
  Matcher m;
  EXPECT_EQ(dropAmbiguous(a, b, matches, 0.0, m.options(), 0.8), 0);
  EXPECT_EQ(matches.size(), 1U);
}

// Two look-alike edges 110 px apart with four unique lines matched between them: taking the
// other edge would put those lines on its wrong side, so it is no rival and both stay.
TEST(Ambiguity, ALookAlikeAcrossLinesMatchedInBetweenIsNoRival) {
  const core::Intrinsics K = intrinsics();
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> byte(0, 255);
  const int bytes = 32;
  const float xs[6] = {100.0F, 120.0F, 140.0F, 160.0F, 180.0F, 210.0F};
  features::Features a;
  a.kind = features::DescriptorKind::FastLbd;
  a.width = K.width;
  a.height = K.height;
  a.descriptors.create(6, bytes, CV_8U);
  for (int i = 0; i < 6; ++i) {
    a.segments.push_back(features::makeSegment({xs[i], 100.0F}, {xs[i], 300.0F}, K));
    for (int c = 0; c < bytes; ++c) a.descriptors.at<std::uint8_t>(i, c) = static_cast<std::uint8_t>(byte(rng));
  }
  // The two edges (0 and 5) one bit apart.
  a.descriptors.row(0).copyTo(a.descriptors.row(5));
  a.descriptors.at<std::uint8_t>(5, 0) ^= 1U;
  features::Features b = a;
  for (int i = 0; i < 6; ++i) {
    const cv::Point2f d(6.0F, 0.0F);
    b.segments[static_cast<std::size_t>(i)] = features::makeSegment(a.segments[static_cast<std::size_t>(i)].a + d,
                                                                    a.segments[static_cast<std::size_t>(i)].b + d, K);
    cv::Mat row = b.descriptors.row(i);
    flip(row, 0, 100, 8);
  }
  std::vector<Match> matches;
  for (int i = 0; i < 6; ++i) matches.push_back({i, i, 8});
  Matcher m;
  EXPECT_EQ(dropAmbiguous(a, b, matches, 0.0, m.options(), 0.8), 0);
  EXPECT_EQ(matches.size(), 6U);
  // Without the lines in between the two edges rival each other.
  std::vector<Match> alone{{0, 0, 8}, {5, 5, 8}};
  EXPECT_EQ(dropAmbiguous(a, b, alone, 0.0, m.options(), 0.8), 2);
}

}  // namespace
}  // namespace linenav::matching
