// SPDX-License-Identifier: MIT
// Joining a route into a map where the views match; see map_merge.hpp.
#include "linenav/pipeline/map/map_merge.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>

#include "linenav/pipeline/map/graph.hpp"

namespace linenav::map {

namespace {

// Key images within `depth` edges of `from`, either direction.
std::vector<int> near(const Map& map, int from, int depth) {
  std::vector<int> dist(map.size(), -1);
  std::deque<int> open{from};
  dist[static_cast<std::size_t>(from)] = 0;
  std::vector<int> out;
  while (!open.empty()) {
    const int u = open.front();
    open.pop_front();
    out.push_back(u);
    if (dist[static_cast<std::size_t>(u)] >= depth) continue;
    for (int v : map.neighbours(u)) {
      if (dist[static_cast<std::size_t>(v)] < 0) {
        dist[static_cast<std::size_t>(v)] = dist[static_cast<std::size_t>(u)] + 1;
        open.push_back(v);
      }
    }
  }
  return out;
}

core::Pose2 relative(const core::Pose2& a, const core::Pose2& b) {
  const double c = std::cos(a.theta);
  const double s = std::sin(a.theta);
  const double dx = b.x - a.x;
  const double dy = b.y - a.y;
  return {c * dx + s * dy, -s * dx + c * dy, core::wrapAngle(b.theta - a.theta)};
}

// The edge that replaces NEW's edge a -> b when a or b was replaced by a BASE key image.
Edge joinEdge(const Map& add, int a, int b, int from, int to, const std::string& name) {
  Edge e{from, to, name};
  const Edge* original = findEdge(add, a, b);
  e.length_m = original != nullptr ? edgeLength(add, *original) : std::nullopt;
  e.time_s = original != nullptr ? edgeTime(add, *original) : std::max(0.0, add.key(b).time_s - add.key(a).time_s);
  if (add.key(a).pose && add.key(b).pose) e.step = relative(*add.key(a).pose, *add.key(b).pose);
  return e;
}

}  // namespace

std::string describe(const JoinFigures& j) {
  if (!j.tried) return "not tried";
  char buf[320];
  std::snprintf(
      buf, sizeof buf,
      "key image %d of the new route ~ key image %d of the map: %d two-view matches (best elsewhere: %d at key "
      "image %d), %d three-view triplets with key image %d, trifocal inlier ratio %.2f (%d inliers)",
      j.new_key, j.base_key, j.matches, j.rival_matches, j.rival_key, j.triplets, j.neighbour, j.inlier_ratio,
      j.inliers);
  return std::string(buf) + (j.joined ? ": joined" : ": not joined, " + j.why);
}

JoinFigures findJoin(const Map& base, const KeyImage& key, const MergeOptions& options) {
  JoinFigures j;
  j.tried = true;
  const int min_matches = options.min_matches > 0 ? options.min_matches : base.params().min_three_view_matches;
  const double min_ratio = options.min_inlier_ratio >= 0.0 ? options.min_inlier_ratio : base.params().min_inlier_ratio;
  matching::Matcher matcher(options.match);
  std::vector<matching::Match> matches;
  std::vector<int> counts(base.size(), 0);
  for (const KeyImage& b : base.keyImages()) {
    matcher.match2(key.features, b.features, matches);
    counts[static_cast<std::size_t>(b.id)] = static_cast<int>(matches.size());
    if (j.base_key < 0 || counts[static_cast<std::size_t>(b.id)] > j.matches) {
      j.base_key = b.id;
      j.matches = counts[static_cast<std::size_t>(b.id)];
    }
  }
  if (j.base_key < 0) {
    j.why = "the map has no key images";
    return j;
  }
  const std::vector<int> close = near(base, j.base_key, 2);
  for (const KeyImage& b : base.keyImages()) {
    if (std::find(close.begin(), close.end(), b.id) != close.end()) continue;
    if (j.rival_key < 0 || counts[static_cast<std::size_t>(b.id)] > j.rival_matches) {
      j.rival_key = b.id;
      j.rival_matches = counts[static_cast<std::size_t>(b.id)];
    }
  }
  // Three views: the new key image, its best match and the neighbour of that one sharing more
  // of its lines.
  for (int nb : base.neighbours(j.base_key)) {
    if (j.neighbour < 0 || counts[static_cast<std::size_t>(nb)] > counts[static_cast<std::size_t>(j.neighbour)]) {
      j.neighbour = nb;
    }
  }
  if (j.neighbour >= 0) {
    std::vector<matching::TripletMatch> triplets;
    matcher.match3(key.features, base.key(j.base_key).features, base.key(j.neighbour).features, triplets);
    j.triplets = static_cast<int>(triplets.size());
    if (triplets.size() >= matching::kTrifocalMinLines) {
      const std::vector<matching::LineTriplet> lines =
          matching::lineTriplets(key.features, base.key(j.base_key).features, base.key(j.neighbour).features, triplets);
      if (const std::optional<matching::RansacResult> r = matching::ransacTrifocal(lines, options.ransac)) {
        j.inliers = static_cast<int>(r->inlier_count);
        j.inlier_ratio = r->inlier_ratio;
      }
    }
  }
  char buf[160];
  if (j.matches < min_matches) {
    std::snprintf(buf, sizeof buf, "too few two-view matches (%d < %d)", j.matches, min_matches);
  } else if (j.neighbour < 0) {
    std::snprintf(buf, sizeof buf, "key image %d has no neighbour for the three-view check", j.base_key);
  } else if (j.triplets < static_cast<int>(matching::kTrifocalMinLines)) {
    std::snprintf(buf, sizeof buf, "too few three-view triplets for a trifocal tensor (%d < %zu)", j.triplets,
                  matching::kTrifocalMinLines);
  } else if (j.inlier_ratio < min_ratio) {
    std::snprintf(buf, sizeof buf, "the trifocal check fails (inlier ratio %.2f < %.2f)", j.inlier_ratio, min_ratio);
  } else if (j.rival_key >= 0 && j.matches < options.min_margin * j.rival_matches) {
    std::snprintf(buf, sizeof buf,
                  "ambiguous: key image %d elsewhere in the map matches nearly as well (%d vs %d, margin %.2f)",
                  j.rival_key, j.rival_matches, j.matches, options.min_margin);
  } else {
    j.joined = true;
    return j;
  }
  j.why = buf;
  return j;
}

MergeResult mergeRoute(const Map& base, const Map& add, const MergeOptions& options) {
  if (options.name.empty()) throw MergeError("map merge: the new route needs a name");
  if (base.size() < 2)
    throw MergeError("map merge: the map has " + std::to_string(base.size()) + " key image(s), needs 2");
  if (add.size() < 2) {
    throw MergeError("map merge: the new route has " + std::to_string(add.size()) + " key image(s), needs 2");
  }
  checkIntrinsics(base.intrinsics(), add.intrinsics(), "map merge: the new route");
  if (base.params().descriptor != add.params().descriptor ||
      base.params().describe_smoothing_px != add.params().describe_smoothing_px) {
    throw MergeError(std::string("map merge: the new route's descriptors (") + toString(add.params().descriptor) +
                     ", describe_smoothing_px " + std::to_string(add.params().describe_smoothing_px) +
                     ") differ from the map's (" + toString(base.params().descriptor) + ", " +
                     std::to_string(base.params().describe_smoothing_px) + "): its lines would not match");
  }
  const std::vector<std::string> add_routes = routeNames(add);
  if (add_routes.size() != 1) {
    throw MergeError("map merge: the new route's map holds " + std::to_string(add_routes.size()) + " routes (" +
                     routeList(add) + "); merge one taught route at a time");
  }
  checkRoutes(base);
  const std::vector<int> chain = routeChain(add, add_routes.front());
  std::vector<std::string> base_routes = routeNames(base);
  const std::string renamed = options.base_name.empty() ? std::string(kDefaultRoute) : options.base_name;
  if (!options.base_name.empty()) {
    std::replace(base_routes.begin(), base_routes.end(), std::string(kDefaultRoute), options.base_name);
  }
  if (std::find(base_routes.begin(), base_routes.end(), options.name) != base_routes.end()) {
    throw MergeError("map merge: the map already has a route named '" + options.name + "' (routes: " + routeList(base) +
                     ")");
  }
  const auto has_arcs = [](const Map& m) {
    return std::all_of(m.keyImages().begin(), m.keyImages().end(), [](const KeyImage& k) { return k.arc_m; });
  };
  if (has_arcs(base) != has_arcs(add)) {
    throw MergeError(std::string("map merge: ") + (has_arcs(base) ? "the map" : "the new route") +
                     " has taught distances (arc_m) and " + (has_arcs(base) ? "the new route" : "the map") +
                     " has none; rebuild both from recordings with odometry");
  }

  MergeResult out;
  out.start = findJoin(base, add.key(chain.front()), options);
  out.start.new_key = chain.front();
  if (out.start.joined && add.start()) {
    const RouteStart& s = *add.start();
    const std::vector<int> close =
        s.key_image < static_cast<int>(base.size()) ? near(base, s.key_image, 2) : std::vector<int>{};
    if (std::find(close.begin(), close.end(), out.start.base_key) == close.end()) {
      throw MergeError("map merge: the new route's teach was localized at key image " + std::to_string(s.key_image) +
                       " of " + s.map + " (" + std::to_string(s.matches) + " matches), but its first key image " +
                       "matches key image " + std::to_string(out.start.base_key) +
                       " best, more than two edges away: refusing a join the teach does not confirm (" +
                       describe(out.start) + ")");
    }
  }
  if (options.join_end) {
    out.end = findJoin(base, add.key(chain.back()), options);
    out.end.new_key = chain.back();
  }
  if (!out.start.joined && !out.end.joined) {
    throw MergeError("map merge: no confident join of the new route into the map; at its start: " +
                     describe(out.start) + (out.end.tried ? "; at its end: " + describe(out.end) : std::string()));
  }
  // The kept key images of NEW: chain[s..e].
  const std::size_t s = out.start.joined ? 1 : 0;
  const std::size_t e = out.end.joined ? chain.size() - 2 : chain.size() - 1;
  if (s > e)
    throw MergeError("map merge: both ends of the new route join the map; nothing is left to add between them");

  Map merged(base.intrinsics(), base.params());
  for (const KeyImage& k : base.keyImages()) merged.addKeyImage(k);
  for (Edge edge : base.edges()) {
    if (edge.route == kDefaultRoute) edge.route = renamed;
    merged.connect(std::move(edge));
  }
  std::vector<int> id(add.size(), -1);
  for (std::size_t i = s; i <= e; ++i) {
    KeyImage k = add.key(chain[i]);
    id[static_cast<std::size_t>(chain[i])] = merged.addKeyImage(std::move(k));
  }
  if (out.start.joined)
    merged.connect(joinEdge(add, chain[0], chain[1], out.start.base_key, id[chain[1]], options.name));
  for (std::size_t i = s; i < e; ++i) {
    const Edge* original = findEdge(add, chain[i], chain[i + 1]);
    Edge edge = *original;
    edge.from = id[static_cast<std::size_t>(chain[i])];
    edge.to = id[static_cast<std::size_t>(chain[i + 1])];
    edge.route = options.name;
    merged.connect(std::move(edge));
  }
  if (out.end.joined) {
    merged.connect(
        joinEdge(add, chain[e], chain[e + 1], id[static_cast<std::size_t>(chain[e])], out.end.base_key, options.name));
  }
  checkRoutes(merged);
  out.added = static_cast<int>(e - s + 1);
  out.map = std::move(merged);
  return out;
}

}  // namespace linenav::map
