// SPDX-License-Identifier: MIT
// Route planning in a map of several taught routes (graph.hpp): a request (a route by name,
// or a key image to go to) becomes the shortest path by taught distance through the graph,
// and that path becomes a linear map, the route view, which the Localizer and the Navigator
// follow exactly as they follow a map taught in one go: initial localization over its key
// images, successive localization along it, the end approach at its last key image.
//
// Why a view and not a Navigator that walks the graph: successive localization compares I_a
// with I_P, I_N and I_NN, and at a junction I_NN depends on where the robot is going; with the
// route chosen before the start, every key image has one successor and the Navigator's
// switching, bridging and end-of-route logic stays the one that was measured.
//
// Guarantees:
// - planRoute throws MapError naming the unknown route ("no route 'x' in the map (routes:
//   main, arm1)"), the unknown key image ("no key image 57 in the map (0..40)") or the two key
//   images with no taught path between them; it never returns an empty plan.
// - Distances: metres when every edge of the map has one (graph.hpp edgeLength), else the
//   teach time along the edges (seconds): one unit for the whole map, so a join never
//   compares metres with seconds.
// - The view: key images renumbered 0..n-1 in the planned order, with edges 0 -> 1 -> ... and
//   the route name of each edge kept; arc_m the planned distance from the first (when the map
//   has metres, else unset), time_s the planned teach time; poses carried across each join by
//   its step (the pose of the next key image in the frame of the join's first), so the taught
//   heading (map::Route) is continuous where two teach runs' odometry frames meet. nodes[i]
//   is the map key image of view key image i.
// - Planning does not start anything: it only loads and checks (route_planner is called
//   before the operator's repeat command starts motion, daemon.cpp).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "linenav/pipeline/map/map.hpp"

namespace linenav::map {

struct RouteRequest {
  // The taught route of this name, edge by edge as taught; when it begins at a key image of
  // another route (a branch joined there), preceded by the shortest taught path from `from`
  // to that key image. "" = not given.
  std::string route;
  // Or: the shortest taught path from `from` to this key image.
  std::optional<int> to;
  // Where the plan starts; default key image 0 (where the first route was taught from).
  std::optional<int> from;
  [[nodiscard]] bool empty() const noexcept { return route.empty() && !to && !from; }
};

// "route arm1", "to key image 40", "route main" for a request that names nothing.
[[nodiscard]] std::string describe(const RouteRequest& r);

struct PlannedRoute {
  std::vector<int> nodes;           // map key images, first to last
  std::vector<std::string> routes;  // the route of each edge (nodes.size() - 1)
  double length = 0.0;              // in `metres` ? m : s
  bool metres = true;
  int joins = 0;  // edges where the plan changes route
};

// With an empty request (or only `from`): the map's first route (kDefaultRoute for a map of
// one teach).
[[nodiscard]] PlannedRoute planRoute(const Map& map, const RouteRequest& request);

struct RouteView {
  Map map;
  std::vector<int> nodes;
  PlannedRoute plan;
};

[[nodiscard]] RouteView routeView(const Map& map, const PlannedRoute& plan);
[[nodiscard]] RouteView routeView(const Map& map, const RouteRequest& request);

// "0 -> ... -> 9 (main) -> 25 -> ... -> 40 (arm1): 41 key images, 9.87 m, 1 join"
[[nodiscard]] std::string describe(const PlannedRoute& plan);

}  // namespace linenav::map
