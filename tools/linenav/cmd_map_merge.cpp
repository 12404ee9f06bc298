// SPDX-License-Identifier: MIT
// `linenav map merge BASE NEW --out OUT`: joins the route of map NEW into map BASE where their
// views match (map_merge.hpp), writing the graph to OUT. `linenav map route MAP [--route NAME |
// --to KEY] [--from KEY]`: the routes of a map and the plan a repeat would follow
// (route_planner.hpp), without moving anything.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>

#include "command.hpp"
#include "linenav/pipeline/map/graph.hpp"
#include "linenav/pipeline/map/map_merge.hpp"
#include "linenav/pipeline/map/map_store.hpp"
#include "linenav/pipeline/map/route_planner.hpp"

namespace linenav::tools {

namespace {

namespace fs = std::filesystem;

nlohmann::json toJson(const map::JoinFigures& j) {
  if (!j.tried) return nullptr;
  return {{"joined", j.joined},
          {"new_key", j.new_key},
          {"base_key", j.base_key},
          {"matches", j.matches},
          {"rival_key", j.rival_key},
          {"rival_matches", j.rival_matches},
          {"neighbour", j.neighbour},
          {"triplets", j.triplets},
          {"inliers", j.inliers},
          {"inlier_ratio", j.inlier_ratio},
          {"why", j.why}};
}

struct MergeArgs {
  std::string base;
  std::string add;
  std::string out;
  std::string name;
  std::string base_name;
  bool no_end = false;
  int min_matches = -1;
  double min_inlier_ratio = -1.0;
  double min_margin = map::MergeOptions{}.min_margin;
  bool json = false;
};

int merge(const MergeArgs& a) {
  const map::Map base = map::loadMap(a.base);
  const map::Map add = map::loadMap(a.add);
  map::MergeOptions o;
  o.name = a.name.empty() ? fs::path(a.add).lexically_normal().filename().string() : a.name;
  o.base_name = a.base_name;
  o.join_end = !a.no_end;
  o.min_matches = a.min_matches;
  o.min_inlier_ratio = a.min_inlier_ratio;
  o.min_margin = a.min_margin;
  if (add.start()) {
    std::error_code ec;
    if (!fs::equivalent(add.start()->map, a.base, ec)) {
      std::fprintf(stderr,
                   "linenav map merge: note: %s was localized in %s before its teach, not in %s; the join is checked "
                   "against key image %d anyway\n",
                   a.add.c_str(), add.start()->map.c_str(), a.base.c_str(), add.start()->key_image);
    }
  }
  map::MergeResult r;
  try {
    r = map::mergeRoute(base, add, o);
  } catch (const map::MergeError& e) {
    if (a.json) printJson({{"ok", false}, {"error", e.what()}});
    std::fprintf(stderr, "linenav %s\n", e.what());  // the message starts with "map merge:"
    return kExitFailure;
  }
  map::saveMap(r.map, a.out);
  if (a.json) {
    printJson({{"ok", true},
               {"map", a.out},
               {"route", o.name},
               {"key_images", r.map.size()},
               {"edges", r.map.edges().size()},
               {"added", r.added},
               {"start", toJson(r.start)},
               {"end", toJson(r.end)},
               {"routes", map::routeNames(r.map)}});
    return kExitOk;
  }
  std::printf("route %s joined into %s: %d key images added, saved to %s (%zu key images, %zu edges)\n", o.name.c_str(),
              a.base.c_str(), r.added, a.out.c_str(), r.map.size(), r.map.edges().size());
  std::printf("  start: %s\n", map::describe(r.start).c_str());
  if (r.end.tried) std::printf("  end:   %s\n", map::describe(r.end).c_str());
  std::printf("%s", map::describeGraph(r.map).c_str());
  return kExitOk;
}

struct RouteArgs {
  std::string map;
  std::string route;
  int to = -1;
  int from = -1;
  bool json = false;
};

int route(const RouteArgs& a) {
  map::LoadOptions lo;
  lo.images = false;
  const map::Map m = map::loadMap(a.map, lo);
  map::RouteRequest req;
  req.route = a.route;
  if (a.to >= 0) req.to = a.to;
  if (a.from >= 0) req.from = a.from;
  map::PlannedRoute plan;
  try {
    plan = map::planRoute(m, req);
  } catch (const map::MapError& e) {
    if (a.json) printJson({{"ok", false}, {"error", e.what()}});
    std::fprintf(stderr, "linenav map route: %s\n", e.what());
    return kExitUsage;
  }
  if (a.json) {
    printJson({{"ok", true},
               {"map", a.map},
               {"request", map::describe(req)},
               {"nodes", plan.nodes},
               {"routes", plan.routes},
               {"length", plan.length},
               {"unit", plan.metres ? "m" : "s"},
               {"joins", plan.joins}});
    return kExitOk;
  }
  std::printf("%s", map::describeGraph(m).c_str());
  std::printf("plan (%s): %s\n", map::describe(req).c_str(), map::describe(plan).c_str());
  std::string nodes;
  for (int k : plan.nodes) nodes += (nodes.empty() ? "" : " ") + std::to_string(k);
  std::printf("  key images: %s\n", nodes.c_str());
  return kExitOk;
}

}  // namespace

void register_map_merge(CLI::App& app) {
  CLI::App& group = commandGroup(app, "map", "Build and inspect maps of taught paths");

  static MergeArgs m;
  auto* merge_cmd = group.add_subcommand(
      "merge", "Join the route of map NEW into map BASE where their views match (a map of several routes)");
  merge_cmd->add_option("BASE", m.base, "map to join into (unchanged)")->required();
  merge_cmd->add_option("NEW", m.add, "map of one newly taught route")->required();
  merge_cmd->add_option("--out", m.out, "map directory to write (replaced atomically)")->required();
  merge_cmd->add_option("--name", m.name, "the new route's name (default: NEW's directory name)");
  merge_cmd->add_option("--base-name", m.base_name, "rename BASE's route 'main' to this");
  merge_cmd->add_flag("--no-end", m.no_end, "join at the new route's start only");
  merge_cmd->add_option("--min-matches", m.min_matches,
                        "two-view matches a join needs (default: BASE's parameters.min_three_view_matches)");
  merge_cmd->add_option("--min-inlier-ratio", m.min_inlier_ratio,
                        "trifocal inlier ratio a join needs (default: BASE's parameters.min_inlier_ratio)");
  merge_cmd
      ->add_option("--min-margin", m.min_margin,
                   "a join's matches over the best elsewhere in BASE (more than two edges away)")
      ->capture_default_str();
  addJsonFlag(merge_cmd, m.json);
  merge_cmd->callback([] {
    const int rc = merge(m);
    if (rc != 0) exitWith(rc);
  });

  static RouteArgs r;
  auto* route_cmd =
      group.add_subcommand("route", "Print a map's routes and the plan a repeat would follow (moves nothing)");
  route_cmd->add_option("MAP", r.map, "map directory")->required();
  auto* by_name = route_cmd->add_option("--route", r.route, "the taught route of this name");
  route_cmd->add_option("--to", r.to, "or: the shortest taught path to this key image")->excludes(by_name);
  route_cmd->add_option("--from", r.from, "start at this key image (default 0)");
  addJsonFlag(route_cmd, r.json);
  route_cmd->callback([] {
    const int rc = route(r);
    if (rc != 0) exitWith(rc);
  });
}

}  // namespace linenav::tools
