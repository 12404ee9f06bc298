// SPDX-License-Identifier: MIT
// The map as a graph of taught routes (map.hpp): which routes it holds, each route's chain of
// key images, and the taught distance and time along an edge.
//
// Guarantees:
// - A route is a chain: its edges, in map order, form one path without a fork or a cycle
//   (checkRoutes refuses anything else, naming the route and the key image). A route's first
//   key image may belong to another route (the place the route was joined at, map_merge.hpp),
//   and so may its last.
// - edgeLength is in metres when the map knows distances along that edge: the join's own
//   length_m, else the difference of the two key images' arc_m (taught odometry), else the
//   distance between their poses; nullopt otherwise. edgeTime likewise in seconds (the
//   join's time_s, else the capture time difference, at least 0).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "linenav/pipeline/map/map.hpp"

namespace linenav::map {

// The route names in the order their first edge appears.
[[nodiscard]] std::vector<std::string> routeNames(const Map& map);
// The key images of route `name` from its first to its last; throws MapError naming the
// routes the map has when there is no such route, or naming the key image where the route
// forks or loops.
[[nodiscard]] std::vector<int> routeChain(const Map& map, const std::string& name);
// Every route is a chain (routeChain succeeds for each); throws MapError otherwise.
void checkRoutes(const Map& map);
// No key image has more than one successor or more than one predecessor (what a single
// teach builds, and a route view): what the Localizer's next()/previous() can follow.
[[nodiscard]] bool isLinear(const Map& map) noexcept;
// "main, branch" (for messages).
[[nodiscard]] std::string routeList(const Map& map);

[[nodiscard]] std::optional<double> edgeLength(const Map& map, const Edge& e);
[[nodiscard]] double edgeTime(const Map& map, const Edge& e);
// The edge from -> to, or nullptr.
[[nodiscard]] const Edge* findEdge(const Map& map, int from, int to) noexcept;

// The map in text: one line per route (name, key images, length) and the joins, e.g.
//   route main: 0 -> 1 -> ... -> 24 (24 edges, 8.41 m)
//   route arm1: 9 -> 25 -> ... -> 40 (16 edges, 5.02 m), joins main at 9
[[nodiscard]] std::string describeGraph(const Map& map);

}  // namespace linenav::map
