// SPDX-License-Identifier: MIT
// Routes in the map's graph; see graph.hpp.
#include "linenav/pipeline/map/graph.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

namespace linenav::map {

std::vector<std::string> routeNames(const Map& map) {
  std::vector<std::string> out;
  for (const Edge& e : map.edges()) {
    if (std::find(out.begin(), out.end(), e.route) == out.end()) out.push_back(e.route);
  }
  return out;
}

std::string routeList(const Map& map) {
  std::string out;
  for (const std::string& n : routeNames(map)) out += (out.empty() ? "" : ", ") + n;
  return out.empty() ? std::string("none: the map has no edges") : out;
}

std::vector<int> routeChain(const Map& map, const std::string& name) {
  std::vector<const Edge*> edges;
  for (const Edge& e : map.edges()) {
    if (e.route == name) edges.push_back(&e);
  }
  if (edges.empty()) throw MapError("no route '" + name + "' in the map (routes: " + routeList(map) + ")");
  const auto bad = [&](int key, const std::string& what) {
    return MapError("route '" + name + "' " + what + " at key image " + std::to_string(key) +
                    ": a route must be one chain of key images");
  };
  // Successor and predecessor within the route; a fork or a merge is refused.
  std::vector<int> next(map.size(), -1);
  std::vector<int> prev(map.size(), -1);
  for (const Edge* e : edges) {
    if (next[static_cast<std::size_t>(e->from)] >= 0) throw bad(e->from, "forks");
    if (prev[static_cast<std::size_t>(e->to)] >= 0) throw bad(e->to, "has two predecessors");
    next[static_cast<std::size_t>(e->from)] = e->to;
    prev[static_cast<std::size_t>(e->to)] = e->from;
  }
  int first = -1;
  for (const Edge* e : edges) {
    if (prev[static_cast<std::size_t>(e->from)] < 0) {
      if (first >= 0 && first != e->from) throw bad(e->from, "has a second start");
      first = e->from;
    }
  }
  if (first < 0) throw bad(edges.front()->from, "loops back");
  std::vector<int> chain{first};
  while (next[static_cast<std::size_t>(chain.back())] >= 0) {
    chain.push_back(next[static_cast<std::size_t>(chain.back())]);
    if (chain.size() > edges.size() + 1) throw bad(chain.back(), "loops back");
  }
  if (chain.size() != edges.size() + 1) throw bad(first, "is not connected");
  return chain;
}

bool isLinear(const Map& map) noexcept {
  std::vector<int> out(map.size(), 0);
  std::vector<int> in(map.size(), 0);
  for (const Edge& e : map.edges()) {
    if (++out[static_cast<std::size_t>(e.from)] > 1 || ++in[static_cast<std::size_t>(e.to)] > 1) return false;
  }
  return true;
}

void checkRoutes(const Map& map) {
  for (const std::string& n : routeNames(map)) (void)routeChain(map, n);
}

std::optional<double> edgeLength(const Map& map, const Edge& e) {
  if (e.length_m) return *e.length_m;
  const KeyImage& a = map.key(e.from);
  const KeyImage& b = map.key(e.to);
  if (a.arc_m && b.arc_m) return std::max(0.0, *b.arc_m - *a.arc_m);
  if (a.pose && b.pose) return std::hypot(b.pose->x - a.pose->x, b.pose->y - a.pose->y);
  return std::nullopt;
}

double edgeTime(const Map& map, const Edge& e) {
  if (e.time_s) return *e.time_s;
  return std::max(0.0, map.key(e.to).time_s - map.key(e.from).time_s);
}

const Edge* findEdge(const Map& map, int from, int to) noexcept {
  for (const Edge& e : map.edges()) {
    if (e.from == from && e.to == to) return &e;
  }
  return nullptr;
}

std::string describeGraph(const Map& map) {
  std::string out;
  char buf[256];
  for (const std::string& name : routeNames(map)) {
    const std::vector<int> chain = routeChain(map, name);
    double length = 0.0;
    bool metres = true;
    for (std::size_t i = 1; i < chain.size(); ++i) {
      const std::optional<double> l = edgeLength(map, *findEdge(map, chain[i - 1], chain[i]));
      metres = metres && l.has_value();
      length += l.value_or(0.0);
    }
    std::string nodes;
    if (chain.size() <= 6) {
      for (int k : chain) nodes += (nodes.empty() ? "" : " -> ") + std::to_string(k);
    } else {
      nodes =
          std::to_string(chain[0]) + " -> " + std::to_string(chain[1]) + " -> ... -> " + std::to_string(chain.back());
    }
    if (metres) {
      std::snprintf(buf, sizeof buf, " (%zu edges, %.2f m)", chain.size() - 1, length);
    } else {
      std::snprintf(buf, sizeof buf, " (%zu edges)", chain.size() - 1);
    }
    out += "route " + name + ": " + nodes + buf;
    // Joins: the first and last key images when another route owns them.
    std::set<std::string> at_start;
    std::set<std::string> at_end;
    for (const Edge& e : map.edges()) {
      if (e.route == name) continue;
      if (e.from == chain.front() || e.to == chain.front()) at_start.insert(e.route);
      if (e.from == chain.back() || e.to == chain.back()) at_end.insert(e.route);
    }
    const Edge* first = findEdge(map, chain[0], chain[1]);
    const Edge* last = findEdge(map, chain[chain.size() - 2], chain.back());
    for (const std::string& r : at_start) {
      if (first->length_m || first->step) out += ", joins " + r + " at " + std::to_string(chain.front());
    }
    for (const std::string& r : at_end) {
      if (last->length_m || last->step) out += ", rejoins " + r + " at " + std::to_string(chain.back());
    }
    out += "\n";
  }
  return out;
}

}  // namespace linenav::map
