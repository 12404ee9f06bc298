// SPDX-License-Identifier: MIT
// Maps of several routes (issue 20 point 3): the graph's routes, route planning by taught
// distance, the linear route view the Navigator follows, and the store's format 3 (routes,
// joins, start) with format 2 maps loading as a single route. Crafted key images, no
// rendering.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "linenav/core/durable_file.hpp"
#include "linenav/core/yaml_reader.hpp"
#include "linenav/pipeline/features/line_geometry.hpp"
#include "linenav/pipeline/map/graph.hpp"
#include "linenav/pipeline/map/map_store.hpp"
#include "linenav/pipeline/map/navigator.hpp"
#include "linenav/pipeline/map/route.hpp"
#include "linenav/pipeline/map/route_planner.hpp"
#include "linenav/tests/support/intrinsics.hpp"
#include "linenav/tests/support/random_features.hpp"

namespace linenav::map {
namespace {

namespace fs = std::filesystem;

KeyImage key(std::mt19937& rng, double x, double y, double theta, double arc, double t) {
  KeyImage k;
  k.time_s = t;
  k.pose = core::Pose2{x, y, theta};
  k.arc_m = arc;
  k.features = test::randomFeatures(rng, test::testIntrinsics(), 12);
  return k;
}

// A T: route main 0 -> 1 -> 2 -> 3 -> 4 along x (1 m apart), route arm from key image 2 to
// 5 -> 6 along y (its own odometry frame: the arm's teach started at the origin facing +x, so
// its key images are at (0.5, 0), then turned: (1, 1, pi/2)). The join 2 -> 5 carries the
// arm's first step.
Map tee() {
  std::mt19937 rng(3);
  Map m(test::testIntrinsics(), MapParams{});
  for (int i = 0; i < 5; ++i) m.appendKeyImage(key(rng, i, 0, 0, i, 2.0 * i));
  const int a = m.addKeyImage(key(rng, 0.5, 0, 0, 0.5, 3.0));  // arc from the arm's own start
  const int b = m.addKeyImage(key(rng, 1.0, 1.0, M_PI / 2, 1.7, 9.0));
  Edge join(2, a, "arm");
  join.length_m = 0.5;
  join.time_s = 3.0;
  join.step = core::Pose2{0.5, 0.0, 0.0};
  m.connect(join);
  m.connect(Edge(a, b, "arm"));
  return m;
}

TEST(RouteGraph, RoutesAreNamedChainsAndAForkIsRefusedNamingTheKeyImage) {
  const Map m = tee();
  EXPECT_EQ(routeNames(m), (std::vector<std::string>{"main", "arm"}));
  EXPECT_EQ(routeChain(m, "main"), (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(routeChain(m, "arm"), (std::vector<int>{2, 5, 6}));
  EXPECT_FALSE(isLinear(m));
  EXPECT_NO_THROW(checkRoutes(m));
  EXPECT_DOUBLE_EQ(*edgeLength(m, *findEdge(m, 2, 5)), 0.5);  // the join's own
  EXPECT_DOUBLE_EQ(*edgeLength(m, *findEdge(m, 5, 6)), 1.2);  // the arm's arc
  EXPECT_DOUBLE_EQ(edgeTime(m, *findEdge(m, 5, 6)), 6.0);
  Map forked = m;
  forked.connect(Edge(1, 6, "arm"));
  try {
    checkRoutes(forked);
    FAIL() << "a route with two starts was accepted";
  } catch (const MapError& e) {
    EXPECT_NE(std::string(e.what()).find("route 'arm'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("key image 6"), std::string::npos) << e.what();
  }
  const std::string text = describeGraph(m);
  EXPECT_NE(text.find("route main: 0 -> 1 -> 2 -> 3 -> 4 (4 edges, 4.00 m)"), std::string::npos) << text;
  EXPECT_NE(text.find("route arm: 2 -> 5 -> 6 (2 edges, 1.70 m), joins main at 2"), std::string::npos) << text;
}

TEST(RoutePlanner, PlansARouteFromKeyImageZeroThroughItsJoin) {
  const Map m = tee();
  const PlannedRoute main = planRoute(m, {});
  EXPECT_EQ(main.nodes, (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(main.joins, 0);
  EXPECT_DOUBLE_EQ(main.length, 4.0);
  RouteRequest arm;
  arm.route = "arm";
  const PlannedRoute a = planRoute(m, arm);
  EXPECT_EQ(a.nodes, (std::vector<int>{0, 1, 2, 5, 6}));
  EXPECT_EQ(a.routes, (std::vector<std::string>{"main", "main", "arm", "arm"}));
  EXPECT_EQ(a.joins, 1);
  EXPECT_DOUBLE_EQ(a.length, 3.7);
  EXPECT_EQ(describe(a), "0 -> ... -> 2 (main) -> ... -> 6 (arm): 5 key images, 3.70 m, 1 join");
  RouteRequest to;
  to.to = 6;
  EXPECT_EQ(planRoute(m, to).nodes, a.nodes);
  to.from = 1;
  EXPECT_EQ(planRoute(m, to).nodes, (std::vector<int>{1, 2, 5, 6}));
}

// Two ways to the same key image: the shorter taught distance wins, not the fewer edges.
TEST(RoutePlanner, TakesTheShortestTaughtDistance) {
  Map m = tee();
  // A detour from 0 to 4 over 7 with a long join: 0 -> 7 (3 m) -> 4 (3 m) against 4 m on main.
  std::mt19937 rng(9);
  const int d = m.addKeyImage(key(rng, 2, -1, 0, 0, 0));
  Edge in(0, d, "detour");
  in.length_m = 3.0;
  Edge out(d, 4, "detour");
  out.length_m = 3.0;
  m.connect(in);
  m.connect(out);
  RouteRequest to;
  to.to = 4;
  EXPECT_EQ(planRoute(m, to).nodes, (std::vector<int>{0, 1, 2, 3, 4}));
  // Make the detour shorter: 1 m + 1 m.
  Map m2 = tee();
  const int d2 = m2.addKeyImage(key(rng, 2, -1, 0, 0, 0));
  in.to = d2;
  in.length_m = 1.0;
  out.from = d2;
  out.length_m = 1.0;
  m2.connect(in);
  m2.connect(out);
  const PlannedRoute p = planRoute(m2, to);
  EXPECT_EQ(p.nodes, (std::vector<int>{0, d2, 4}));
  EXPECT_DOUBLE_EQ(p.length, 2.0);
}

std::string planError(const Map& m, const RouteRequest& r) {
  try {
    (void)planRoute(m, r);
  } catch (const MapError& e) {
    return e.what();
  }
  return "";
}

TEST(RoutePlanner, AnUnknownRouteOrKeyImageOrNoPathIsNamedInTheError) {
  const Map m = tee();
  RouteRequest r;
  r.route = "corridor";
  std::string e = planError(m, r);
  EXPECT_NE(e.find("no route 'corridor'"), std::string::npos) << e;
  EXPECT_NE(e.find("routes: main, arm"), std::string::npos) << e;
  r = {};
  r.to = 57;
  e = planError(m, r);
  EXPECT_NE(e.find("no key image 57"), std::string::npos) << e;
  EXPECT_NE(e.find("0..6"), std::string::npos) << e;
  r = {};
  r.to = 4;
  r.from = 6;  // the arm is a dead end: edges run as taught
  e = planError(m, r);
  EXPECT_NE(e.find("no taught path from key image 6 to key image 4"), std::string::npos) << e;
  r = {};
  r.route = "main";
  r.to = 3;
  EXPECT_NE(planError(m, r).find("not both"), std::string::npos);
}

// The view is a linear map of the planned key images, its distances and times along the plan,
// and the arm's poses carried across the join: the taught heading turns by the arm's turn.
TEST(RouteView, IsALinearMapWithContinuousDistanceTimeAndHeading) {
  const Map m = tee();
  RouteRequest arm;
  arm.route = "arm";
  const RouteView v = routeView(m, arm);
  ASSERT_EQ(v.map.size(), 5U);
  EXPECT_EQ(v.nodes, (std::vector<int>{0, 1, 2, 5, 6}));
  EXPECT_TRUE(isLinear(v.map));
  for (std::size_t i = 0; i < v.map.edges().size(); ++i) {
    EXPECT_EQ(v.map.edges()[i].from, static_cast<int>(i));
    EXPECT_EQ(v.map.edges()[i].to, static_cast<int>(i) + 1);
  }
  EXPECT_DOUBLE_EQ(*v.map.key(3).arc_m, 2.5);
  EXPECT_DOUBLE_EQ(*v.map.key(4).arc_m, 3.7);
  EXPECT_DOUBLE_EQ(v.map.key(3).time_s, 7.0);
  EXPECT_DOUBLE_EQ(v.map.key(4).time_s, 13.0);
  // Key image 5 lies 0.5 m ahead of key image 2 (the join's step), 6 at (2.5, 1) facing +y.
  EXPECT_NEAR(v.map.key(3).pose->x, 2.5, 1e-12);
  EXPECT_NEAR(v.map.key(3).pose->y, 0.0, 1e-12);
  EXPECT_NEAR(v.map.key(4).pose->x, 3.0, 1e-12);
  EXPECT_NEAR(v.map.key(4).pose->y, 1.0, 1e-12);
  const Route route(v.map);
  EXPECT_EQ(route.unit(), Route::Unit::metres);
  EXPECT_NEAR(route.turn(0, 4), M_PI / 2, 1e-12);
  EXPECT_DOUBLE_EQ(route.remaining(0), 3.7);
  // The Navigator takes the view and refuses the graph itself.
  EXPECT_NO_THROW(Navigator(v.map, NavigatorOptions{}));
  EXPECT_THROW(Navigator(m, NavigatorOptions{}), std::invalid_argument);
}

class RouteStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("linenav_route_store_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  [[nodiscard]] std::string yaml() const {
    std::ifstream in(dir_ / "map" / "map.yaml");
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  fs::path dir_;
};

TEST_F(RouteStoreTest, RoundTripKeepsRoutesJoinsAndTheStart) {
  Map m = tee();
  m.setStart(RouteStart{"/maps/hall", 7, 143});
  saveMap(m, dir_ / "map");
  EXPECT_NE(yaml().find("version: 3"), std::string::npos);
  const Map l = loadMap(dir_ / "map");
  EXPECT_EQ(l.edges(), m.edges());
  ASSERT_TRUE(l.start());
  EXPECT_EQ(*l.start(), *m.start());
  EXPECT_EQ(routeChain(l, "arm"), (std::vector<int>{2, 5, 6}));
  RouteRequest arm;
  arm.route = "arm";
  // The daemon's path: load and plan in one (Navigator::load), here without a camera check.
  const auto nav = Navigator::load(dir_ / "map", test::testIntrinsics(), NavigatorOptions{}, arm);
  EXPECT_EQ(nav->map().size(), 5U);
  // For status: the route followed, and the map's key images (graph nodes) of the view's.
  EXPECT_EQ(nav->routeName(), "main > arm");
  EXPECT_EQ((std::vector<int>{nav->node(0), nav->node(1), nav->node(2), nav->node(3), nav->node(4)}),
            (std::vector<int>{0, 1, 2, 5, 6}));
  EXPECT_EQ(nav->node(5), -1);
  EXPECT_EQ(nav->node(-1), -1);
  RouteRequest bad;
  bad.route = "nowhere";
  EXPECT_THROW((void)Navigator::load(dir_ / "map", test::testIntrinsics(), NavigatorOptions{}, bad), MapError);
  // A map of several routes loaded without a request follows its first route.
  const auto first = Navigator::load(dir_ / "map", test::testIntrinsics());
  EXPECT_EQ(first->map().size(), 5U);
  EXPECT_EQ(first->routeName(), "main");
  EXPECT_EQ(first->node(4), 4);
}

// A route's taught distance must not go backwards along its edges; a join carries its own.
TEST_F(RouteStoreTest, LoadRefusesADistanceThatDecreasesAlongARoute) {
  saveMap(tee(), dir_ / "map");
  std::string y = yaml();
  y = y.substr(0, y.rfind("\nsections: {") + 1);
  const auto at = y.find("arc_m: 1.7");
  ASSERT_NE(at, std::string::npos);
  y.replace(at, 10, "arc_m: 0.2");
  std::ofstream(dir_ / "map" / "map.yaml") << core::sealYaml(y);
  try {
    (void)loadMap(dir_ / "map");
    FAIL() << "accepted";
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("edges[5]"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("arc_m must never decrease along a route"), std::string::npos) << e.what();
  }
}

// A map saved by the format 2 store (sealed, edges without route names) loads as one route.
TEST_F(RouteStoreTest, AFormat2MapLoadsAsASingleRoute) {
  std::mt19937 rng(4);
  Map m(test::testIntrinsics(), MapParams{});
  for (int i = 0; i < 4; ++i) m.appendKeyImage(key(rng, 0.4 * i, 0, 0, 0.4 * i, i));
  saveMap(m, dir_ / "map");
  // What format 2 wrote: version 2, {from, to} edges, nothing else changed; sealed again.
  std::string y = yaml();
  y = y.substr(0, y.rfind("\nsections: {") + 1);
  y.replace(y.find("version: 3"), 10, "version: 2");
  for (std::size_t at; (at = y.find(", route: main")) != std::string::npos;) y.erase(at, 13);
  ASSERT_EQ(y.find("route"), std::string::npos) << y;
  std::ofstream(dir_ / "map" / "map.yaml") << core::sealYaml(y);
  const Map l = loadMap(dir_ / "map");
  EXPECT_EQ(routeNames(l), (std::vector<std::string>{kDefaultRoute}));
  EXPECT_EQ(routeChain(l, kDefaultRoute), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_TRUE(isLinear(l));
  EXPECT_EQ(planRoute(l, {}).nodes, (std::vector<int>{0, 1, 2, 3}));
  // A format 2 map with route fields is not what format 2 wrote: refused, naming the key.
  std::string bad = y;
  bad.replace(bad.find("{from: 0, to: 1}"), 16, "{from: 0, to: 1, route: x}");
  std::ofstream(dir_ / "map" / "map.yaml") << core::sealYaml(bad);
  try {
    (void)loadMap(dir_ / "map");
    FAIL() << "accepted";
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("route"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace linenav::map
