// SPDX-License-Identifier: MIT
// Shortest taught path through the map and its linear view; see route_planner.hpp.
#include "linenav/pipeline/map/route_planner.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <queue>

#include "linenav/pipeline/map/graph.hpp"

namespace linenav::map {

namespace {

void checkNode(const Map& map, int id, const char* what) {
  if (id < 0 || id >= static_cast<int>(map.size())) {
    throw MapError(std::string(what) + ": no key image " + std::to_string(id) + " in the map (0.." +
                   std::to_string(static_cast<int>(map.size()) - 1) + ")");
  }
}

bool allMetres(const Map& map) {
  return std::all_of(map.edges().begin(), map.edges().end(),
                     [&](const Edge& e) { return edgeLength(map, e).has_value(); });
}

double cost(const Map& map, const Edge& e, bool metres) {
  return metres ? *edgeLength(map, e) : edgeTime(map, e);
}

// Dijkstra from `from`; the path to `to` (empty when unreachable). Ties: fewer edges, then
// lower key image ids, so the same map gives the same plan.
std::vector<int> shortest(const Map& map, int from, int to, bool metres, double& length) {
  const std::size_t n = map.size();
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  std::vector<int> hops(n, 0);
  std::vector<int> prev(n, -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  dist[static_cast<std::size_t>(from)] = 0.0;
  open.push({0.0, from});
  while (!open.empty()) {
    const auto [d, u] = open.top();
    open.pop();
    if (d > dist[static_cast<std::size_t>(u)]) continue;
    for (const Edge& e : map.edges()) {
      if (e.from != u) continue;
      const double nd = d + cost(map, e, metres);
      const auto v = static_cast<std::size_t>(e.to);
      const int nh = hops[static_cast<std::size_t>(u)] + 1;
      if (nd < dist[v] - 1e-12 || (std::abs(nd - dist[v]) <= 1e-12 && nh < hops[v])) {
        dist[v] = nd;
        hops[v] = nh;
        prev[v] = u;
        open.push({nd, e.to});
      }
    }
  }
  if (!std::isfinite(dist[static_cast<std::size_t>(to)])) return {};
  length = dist[static_cast<std::size_t>(to)];
  std::vector<int> path{to};
  while (path.back() != from) path.push_back(prev[static_cast<std::size_t>(path.back())]);
  std::reverse(path.begin(), path.end());
  return path;
}

core::Pose2 compose(const core::Pose2& a, const core::Pose2& b) {
  const double c = std::cos(a.theta);
  const double s = std::sin(a.theta);
  return {a.x + c * b.x - s * b.y, a.y + s * b.x + c * b.y, core::wrapAngle(a.theta + b.theta)};
}

core::Pose2 inverse(const core::Pose2& a) {
  const double c = std::cos(a.theta);
  const double s = std::sin(a.theta);
  return {-c * a.x - s * a.y, s * a.x - c * a.y, core::wrapAngle(-a.theta)};
}

}  // namespace

std::string describe(const RouteRequest& r) {
  std::string out;
  if (!r.route.empty()) out = "route " + r.route;
  if (r.to) out += (out.empty() ? "" : ", ") + std::string("to key image ") + std::to_string(*r.to);
  if (r.from) out += (out.empty() ? "" : ", ") + std::string("from key image ") + std::to_string(*r.from);
  return out.empty() ? "the map's first route" : out;
}

PlannedRoute planRoute(const Map& map, const RouteRequest& request) {
  if (map.size() < 2 || map.edges().empty()) throw MapError("route planning: the map has no edges");
  if (!request.route.empty() && request.to) {
    throw MapError("route planning: give a route or a key image to go to, not both");
  }
  RouteRequest r = request;
  if (r.route.empty() && !r.to) r.route = map.edges().front().route;
  if (r.from) checkNode(map, *r.from, "--from");
  if (r.to) checkNode(map, *r.to, "--to");
  const bool metres = allMetres(map);
  PlannedRoute plan;
  plan.metres = metres;
  const int from = r.from.value_or(0);
  if (!r.route.empty()) {
    // The route as taught; reached from `from` by the shortest taught path when it begins
    // elsewhere (a branch joined at a key image of another route).
    const std::vector<int> chain = routeChain(map, r.route);
    const auto on = std::find(chain.begin(), chain.end(), from);
    std::vector<int> lead{chain.front()};
    double lead_length = 0.0;
    if (on != chain.end()) {
      plan.nodes.assign(on, chain.end());
    } else {
      lead = shortest(map, from, chain.front(), metres, lead_length);
      if (lead.empty() && !r.from) lead = {chain.front()};  // key image 0 does not lead there: the route alone
      if (lead.empty()) {
        throw MapError("route planning (" + describe(request) + "): no taught path from key image " +
                       std::to_string(from) + " to the start of route '" + r.route + "' (key image " +
                       std::to_string(chain.front()) + "); edges run in the direction they were taught");
      }
      plan.nodes = lead;
      plan.nodes.insert(plan.nodes.end(), chain.begin() + 1, chain.end());
    }
  } else {
    plan.nodes = from == *r.to ? std::vector<int>{} : shortest(map, from, *r.to, metres, plan.length);
    if (plan.nodes.empty()) {
      throw MapError("route planning (" + describe(request) + "): no taught path from key image " +
                     std::to_string(from) + " to key image " + std::to_string(*r.to) + " (routes: " + routeList(map) +
                     "; edges run in the direction they were taught)");
    }
  }
  if (plan.nodes.size() < 2) {
    throw MapError("route planning (" + describe(request) + "): key image " + std::to_string(plan.nodes.front()) +
                   " is the end of route '" + r.route + "'; nothing to drive");
  }
  plan.length = 0.0;
  for (std::size_t i = 1; i < plan.nodes.size(); ++i) {
    const Edge* e = findEdge(map, plan.nodes[i - 1], plan.nodes[i]);
    plan.routes.push_back(e->route);
    plan.length += cost(map, *e, metres);
    if (i > 1 && plan.routes[i - 1] != plan.routes[i - 2]) ++plan.joins;
  }
  return plan;
}

RouteView routeView(const Map& map, const PlannedRoute& plan) {
  RouteView view;
  view.plan = plan;
  view.nodes = plan.nodes;
  view.map = Map(map.intrinsics(), map.params());
  const bool poses = std::all_of(plan.nodes.begin(), plan.nodes.end(), [&](int k) { return map.key(k).pose; });
  double arc = 0.0;
  double time = 0.0;
  // Map pose -> view pose for the key images of the current teach run.
  core::Pose2 frame{};
  for (std::size_t i = 0; i < plan.nodes.size(); ++i) {
    KeyImage k = map.key(plan.nodes[i]);
    const Edge* e = i > 0 ? findEdge(map, plan.nodes[i - 1], plan.nodes[i]) : nullptr;
    if (e != nullptr) {
      arc += plan.metres ? *edgeLength(map, *e) : 0.0;
      time += edgeTime(map, *e);
    }
    if (poses) {
      if (e != nullptr && e->step) {
        // A join: the next key image where the step puts it, and its run's poses with it.
        const core::Pose2 here = compose(view.map.keyImages().back().pose.value(), *e->step);
        frame = compose(here, inverse(*k.pose));
      }
      k.pose = compose(frame, *k.pose);
    } else {
      k.pose.reset();
    }
    k.arc_m = plan.metres ? std::optional<double>(arc) : std::nullopt;
    k.time_s = time;
    const int id = view.map.addKeyImage(std::move(k));
    if (id > 0) {
      Edge ve{id - 1, id, e->route};
      view.map.connect(std::move(ve));
    }
  }
  return view;
}

RouteView routeView(const Map& map, const RouteRequest& request) {
  return routeView(map, planRoute(map, request));
}

std::string describe(const PlannedRoute& plan) {
  std::string out;
  std::size_t start = 0;
  for (std::size_t i = 1; i <= plan.routes.size(); ++i) {
    if (i < plan.routes.size() && plan.routes[i] == plan.routes[start]) continue;
    // Edges start..i-1 of one route: key images nodes[start] .. nodes[i].
    const int a = plan.nodes[start];
    const int b = plan.nodes[i];
    if (out.empty()) out = std::to_string(a);
    out += (i - start > 1 ? " -> ... -> " : " -> ") + std::to_string(b) + " (" + plan.routes[start] + ")";
    start = i;
  }
  char buf[128];
  std::snprintf(buf, sizeof buf, ": %zu key images, %.2f %s, %d join%s", plan.nodes.size(), plan.length,
                plan.metres ? "m" : "s", plan.joins, plan.joins == 1 ? "" : "s");
  return out + buf;
}

}  // namespace linenav::map
