// SPDX-License-Identifier: MIT
// Joining a newly taught route into a map (issue 20 point 3): `linenav map merge BASE NEW`.
//
// NEW is a map of one route, taught from a place BASE knows (and back into it, possibly).
// Its first key image is compared with every key image of BASE (two-view LBD matching, the
// Localizer's initial localization, Sec. II-D); the best one is verified with three views:
// NEW's key image, that BASE key image and its BASE neighbour, the lines matched through all
// three (matching::Matcher::match3, Fig. 1) checked by a trifocal tensor with RANSAC
// (matching::ransacTrifocal), the test Sec. II-C uses to tell the same scene from another.
// A join is made only when it is confident:
//   - two-view matches >= min_matches (the map's own key image criterion by default:
//     parameters.min_three_view_matches, what a key image shares with the next one at least),
//   - triplets >= kTrifocalMinLines and the RANSAC inlier ratio >= min_inlier_ratio (the
//     map's parameters.min_inlier_ratio),
//   - and the best BASE key image has at least min_margin times the matches of the best
//     one more than two edges away from it (a look-alike elsewhere in the map).
// The same is tried for NEW's last key image (a route that comes back into the map). When
// NEW's teach was localized in BASE before it started (Map::start(), RouteStart), the join at
// the start must be found within two edges of that key image, or the merge is refused.
//
// The joined map: BASE's key images and edges unchanged (same ids), then NEW's key images
// (ids from BASE's size on) without the ones a join replaced: NEW's first key image becomes
// the BASE key image it matched (the join edge leads from there to NEW's second), its last
// likewise; the join edges carry NEW's length, time and relative pose between the replaced
// key image and its neighbour (map.hpp, Edge), every NEW edge the route name `name`.
//
// Refused (MergeError, saying why): different intrinsics or descriptors, a route name BASE
// already has, NEW with more than one route or fewer than two key images, taught distances
// in one map but not in the other, no confident join at either end (the figures of the best
// candidate in the message), a start join far from where NEW's teach was localized.
#pragma once

#include <stdexcept>
#include <string>

#include "linenav/pipeline/map/map.hpp"
#include "linenav/pipeline/matching/match.hpp"
#include "linenav/pipeline/matching/trifocal.hpp"

namespace linenav::map {

class MergeError : public MapError {
 public:
  using MapError::MapError;
};

struct MergeOptions {
  std::string name;  // NEW's route name in the joined map; required
  // Rename BASE's routes named kDefaultRoute to this (e.g. "A-B"); "" keeps them.
  std::string base_name;
  matching::Match2Options match;
  matching::RansacOptions ransac;
  int min_matches = -1;          // -1: BASE's parameters.min_three_view_matches
  double min_inlier_ratio = -1;  // -1: BASE's parameters.min_inlier_ratio
  double min_margin = 1.2;
  bool join_end = true;  // also try NEW's last key image
};

// What was found for one end of NEW.
struct JoinFigures {
  bool tried = false;
  bool joined = false;
  int new_key = -1;    // NEW's key image (0 or its last)
  int base_key = -1;   // best BASE key image
  int matches = 0;     // two-view matches with it
  int rival_key = -1;  // best BASE key image more than two edges from base_key
  int rival_matches = 0;
  int neighbour = -1;  // BASE key image of the three-view check
  int triplets = 0;
  int inliers = 0;
  double inlier_ratio = 0.0;
  std::string why;  // why it was not joined ("" when joined)
};
// "key image 0 of NEW ~ key image 9 of BASE: 143 matches (next best 61 at 3), 88 triplets with
// 10, inlier ratio 0.92: joined"
[[nodiscard]] std::string describe(const JoinFigures& j);

struct MergeResult {
  Map map;
  JoinFigures start;
  JoinFigures end;
  int added = 0;  // key images of NEW added
};

[[nodiscard]] MergeResult mergeRoute(const Map& base, const Map& add, const MergeOptions& options);

// Figures of the candidate join of NEW's key image `new_key` in BASE (no join is made).
[[nodiscard]] JoinFigures findJoin(const Map& base, const KeyImage& key, const MergeOptions& options);

}  // namespace linenav::map
