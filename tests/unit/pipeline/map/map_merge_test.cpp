// SPDX-License-Identifier: MIT
// Joining a route into a map (issue 20 point 3, map_merge.hpp) on rendered views of the
// simulated corridor: the base map's key images every 0.5 m along its first leg, new routes
// that start (and end) where the base was taught, one taught elsewhere, and the refusals.
#include "linenav/pipeline/map/map_merge.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "linenav/drivers/sim/renderer.hpp"
#include "linenav/drivers/sim/world.hpp"
#include "linenav/pipeline/map/graph.hpp"
#include "linenav/pipeline/map/route_planner.hpp"

namespace linenav::map {
namespace {

struct Views {
  explicit Views(const std::string& world)
      : K(sim::defaultIntrinsics()),
        renderer(sim::buildScene(sim::loadWorld(sim::findWorld(world))), K),
        extractor(K) {}
  KeyImage at(double x, double y, double theta, double arc) {
    renderer.render({x, y, theta}, gray);
    KeyImage k;
    k.pose = core::Pose2{x, y, theta};
    k.arc_m = arc;
    k.time_s = arc / 0.15;
    extractor.extract(gray, k.features);
    return k;
  }
  core::Intrinsics K;
  sim::Renderer renderer;
  features::Extractor extractor;
  cv::Mat gray;
};

Views& corridor() {
  static Views v("corridor");
  return v;
}

const Map& base() {
  static const Map m = [] {
    Map b(corridor().K, MapParams{});
    for (int i = 0; i <= 12; ++i) b.appendKeyImage(corridor().at(0.5 * i, 0.0, 0.0, 0.5 * i));
    return b;
  }();
  return m;
}

// A route along the corridor from `x0`, `n` key images 0.5 m apart at lateral offset `y`; the
// last one turned by `last_turn` (rad).
Map route(double x0, double y, int n, double last_turn = 0.0) {
  Map m(corridor().K, MapParams{});
  for (int i = 0; i < n; ++i) {
    const double turn = i == n - 1 ? last_turn : 0.0;
    m.appendKeyImage(corridor().at(x0 + 0.5 * i, y, turn, 0.5 * i));
  }
  return m;
}

MergeOptions named(const std::string& name) {
  MergeOptions o;
  o.name = name;
  return o;
}

std::string mergeError(const Map& b, const Map& add, const MergeOptions& o) {
  try {
    (void)mergeRoute(b, add, o);
  } catch (const MergeError& e) {
    return e.what();
  } catch (const MapError& e) {
    return std::string("MapError: ") + e.what();
  }
  return "";
}

// A spur that starts on the base's path at x = 3.2 and ends facing the side wall: joined at its
// start to the base key image taken nearest (x = 3.0 or 3.5), not at its end.
TEST(MapMerge, JoinsARouteAtItsStartWhereTheViewsMatch) {
  const Map spur = route(3.2, 0.0, 3, 1.4);
  const MergeResult r = mergeRoute(base(), spur, named("spur"));
  std::printf("start: %s\nend: %s\n", describe(r.start).c_str(), describe(r.end).c_str());
  ASSERT_TRUE(r.start.joined) << describe(r.start);
  EXPECT_TRUE(r.start.base_key == 6 || r.start.base_key == 7) << describe(r.start);
  EXPECT_GE(r.start.matches, base().params().min_three_view_matches);
  EXPECT_GE(r.start.inlier_ratio, base().params().min_inlier_ratio);
  EXPECT_GT(r.start.matches, r.start.rival_matches);
  EXPECT_TRUE(r.end.tried);
  EXPECT_FALSE(r.end.joined) << describe(r.end);
  EXPECT_FALSE(r.end.why.empty());
  // The base unchanged, the spur's first key image replaced by the base's.
  const Map& m = r.map;
  ASSERT_EQ(m.size(), base().size() + 2);
  EXPECT_EQ(r.added, 2);
  EXPECT_EQ(routeChain(m, "main"), routeChain(base(), "main"));
  const std::vector<int> chain = routeChain(m, "spur");
  EXPECT_EQ(chain, (std::vector<int>{r.start.base_key, 13, 14}));
  const Edge* join = findEdge(m, r.start.base_key, 13);
  ASSERT_NE(join, nullptr);
  EXPECT_NEAR(join->length_m.value_or(-1), 0.5, 1e-9);
  ASSERT_TRUE(join->step);
  EXPECT_NEAR(join->step->x, 0.5, 1e-9);
  // The planner reaches the spur's end through the join.
  RouteRequest to;
  to.route = "spur";
  const PlannedRoute p = planRoute(m, to);
  EXPECT_EQ(p.nodes.back(), 14);
  EXPECT_EQ(p.joins, 1);
  EXPECT_EQ(p.nodes.size(), static_cast<std::size_t>(r.start.base_key) + 3);
}

// A parallel lane 0.3 m to the left from x = 2.2 to 3.2: joined at both ends.
TEST(MapMerge, JoinsAtBothEndsWhenTheRouteComesBackIntoTheMap) {
  const Map lane = route(2.2, 0.3, 3);
  const MergeResult r = mergeRoute(base(), lane, named("lane"));
  std::printf("start: %s\nend: %s\n", describe(r.start).c_str(), describe(r.end).c_str());
  ASSERT_TRUE(r.start.joined) << describe(r.start);
  ASSERT_TRUE(r.end.joined) << describe(r.end);
  EXPECT_TRUE(r.start.base_key == 4 || r.start.base_key == 5) << describe(r.start);
  EXPECT_TRUE(r.end.base_key == 6 || r.end.base_key == 7) << describe(r.end);
  EXPECT_EQ(r.added, 1);
  EXPECT_EQ(routeChain(r.map, "lane"), (std::vector<int>{r.start.base_key, 13, r.end.base_key}));
  EXPECT_NO_THROW(checkRoutes(r.map));
}

// A route taught in another building matches nothing well: refused, with the best figures.
TEST(MapMerge, RefusesARouteThatMatchesNowhereWithTheFigures) {
  Views room("room");
  Map elsewhere(room.K, MapParams{});
  for (int i = 0; i < 3; ++i) elsewhere.appendKeyImage(room.at(1.0 + 0.5 * i, 1.5, 0.0, 0.5 * i));
  const std::string e = mergeError(base(), elsewhere, named("elsewhere"));
  EXPECT_NE(e.find("no confident join"), std::string::npos) << e;
  EXPECT_NE(e.find("at its start: key image 0 of the new route"), std::string::npos) << e;
  EXPECT_NE(e.find("two-view matches"), std::string::npos) << e;
  EXPECT_NE(e.find("not joined"), std::string::npos) << e;
  std::printf("%s\n", e.c_str());
}

TEST(MapMerge, RefusesWithAClearMessage) {
  const Map spur = route(3.2, 0.0, 3, 1.4);
  // A name the map has.
  EXPECT_NE(mergeError(base(), spur, named("main")).find("already has a route named 'main'"), std::string::npos);
  EXPECT_NE(mergeError(base(), spur, named("")).find("needs a name"), std::string::npos);
  // The teach was localized elsewhere in the map than where its first view matches.
  Map hinted = spur;
  hinted.setStart(RouteStart{"/maps/corridor", 12, 90});
  const std::string e = mergeError(base(), hinted, named("spur"));
  EXPECT_NE(e.find("localized at key image 12 of /maps/corridor"), std::string::npos) << e;
  hinted.setStart(RouteStart{"/maps/corridor", 6, 90});
  EXPECT_EQ(mergeError(base(), hinted, named("spur")), "");
  // Another camera.
  Map other = spur;
  core::Intrinsics K = other.intrinsics();
  K.fx += 10.0;
  Map recalibrated(K, other.params());
  for (const KeyImage& k : other.keyImages()) recalibrated.appendKeyImage(k);
  EXPECT_NE(mergeError(base(), recalibrated, named("spur")).find("intrinsics.fx"), std::string::npos);
  // Distances in one map only.
  Map no_arcs = spur;
  for (std::size_t i = 0; i < no_arcs.size(); ++i) no_arcs.key(static_cast<int>(i)).arc_m.reset();
  EXPECT_NE(mergeError(base(), no_arcs, named("spur")).find("taught distances"), std::string::npos);
}

}  // namespace
}  // namespace linenav::map
