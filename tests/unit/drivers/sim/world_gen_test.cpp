// SPDX-License-Identifier: MIT
// The world generator: the same seed gives the same building, the buildings have real sizes
// and a drivable taught path, the seeds span easy and hard cases, the worlds round-trip
// through world files and are addressed as gen:SEED wherever a world name is taken.
#include "linenav/drivers/sim/world_gen.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include "linenav/core/yaml_reader.hpp"
#include "linenav/drivers/sim/teach.hpp"

namespace linenav::sim {
namespace {

// Each world is generated once for all the tests here (generation runs the teach checks).
const WorldDesc& gen(std::uint64_t seed, bool short_world = false) {
  static std::map<std::pair<std::uint64_t, bool>, WorldDesc> cache;
  const auto key = std::make_pair(seed, short_world);
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  return cache.emplace(key, generateWorld({seed, short_world})).first->second;
}

// Distance from p along direction d to the nearest wall segment (walls only), m.
double rayToWall(const Scene& scene, const Eigen::Vector2d& p, const Eigen::Vector2d& d) {
  double best = std::numeric_limits<double>::infinity();
  for (const Segment2& s : scene.obstacles) {
    if (s.what.rfind("wall", 0) != 0) continue;
    const Eigen::Vector2d e = s.b - s.a;
    const double den = d.x() * e.y() - d.y() * e.x();
    if (std::abs(den) < 1e-12) continue;
    const Eigen::Vector2d w = s.a - p;
    const double t = (w.x() * e.y() - w.y() * e.x()) / den;  // along the ray
    const double u = (w.x() * d.y() - w.y() * d.x()) / den;  // along the segment
    if (t > 1e-6 && u >= -1e-9 && u <= 1.0 + 1e-9) best = std::min(best, t);
  }
  return best;
}

TEST(WorldGen, SameSeedSameWorldOtherSeedOtherWorld) {
  EXPECT_EQ(worldToYaml(generateWorld({7, false})), worldToYaml(gen(7)));
  EXPECT_NE(worldToYaml(gen(7)), worldToYaml(gen(8)));
  EXPECT_NE(worldToYaml(gen(7)), worldToYaml(gen(7, true))) << "a short world is not the long one";
}

TEST(WorldGen, CorridorsDoorsLockersAndWallsHaveRealSizes) {
  for (bool short_world : {false, true}) {
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
      const WorldDesc w = gen(seed, short_world);
      SCOPED_TRACE(genAddress({seed, short_world}) + ": " + w.features);
      const Scene scene = buildScene(w);
      const double length = scene.path.length();
      if (short_world) {
        EXPECT_GE(length, 9.0);
        EXPECT_LE(length, 16.0);
      } else {
        EXPECT_GE(length, 18.0);
        EXPECT_LE(length, 45.0);
      }
      // Wall to wall across the path, on straight stretches away from turns, junctions and ends.
      for (double s = 1.0; s < length - 1.0; s += 0.5) {
        if (scene.path.distanceToCorner(s) < 1.8) continue;
        const Eigen::Vector2d p = scene.path.pointAt(s);
        const double h = scene.path.project(p).heading;
        const Eigen::Vector2d left(-std::sin(h), std::cos(h));
        const double across = rayToWall(scene, p, left) + rayToWall(scene, p, -left);
        if (!std::isfinite(across)) continue;  // a side branch opens here
        if (across > 3.0 + 1e-6) continue;     // looking down a side branch
        EXPECT_GE(across, 1.5 - 1e-6) << "at " << s << " m";
      }
      for (const WallDesc& wall : w.walls) {
        EXPECT_GE(wall.height, 2.5 - 1e-9);
        EXPECT_LE(wall.height, 3.1 + 1e-9);
        for (const WallItem& item : wall.items) {
          if (item.kind == WallItem::Kind::Door) {
            const bool single = item.width >= 0.8 - 1e-9 && item.width <= 1.0 + 1e-9;
            const bool dbl = item.width >= 1.6 - 1e-9 && item.width <= 1.8 + 1e-9;
            EXPECT_TRUE(single || dbl) << "door " << item.width << " m wide";
            EXPECT_GE(item.height, 2.0 - 1e-9);
            EXPECT_LE(item.height, 2.1 + 1e-9);
          } else {
            EXPECT_LE(item.bottom + item.height, wall.height);
            EXPECT_GE(item.bottom, 0.5) << "posters hang at eye height";
          }
        }
      }
      for (const BoxDesc& b : w.boxes) {
        if (b.texture != "locker") continue;
        EXPECT_GE(b.size.x(), 0.3 - 0.003);
        EXPECT_LE(b.size.x(), 0.45);
        EXPECT_GE(b.size.y(), 0.45 - 1e-9);
        EXPECT_LE(b.size.y(), 0.5 + 1e-9);
        EXPECT_GE(b.size.z(), 1.75 - 1e-9);
        EXPECT_LE(b.size.z(), 1.95 + 1e-9);
      }
    }
  }
}

// The generator's own guarantee, checked from outside: the scripted teach drives every
// generated path (both look-aheads) without its footprint coming within 0.1 m of anything.
TEST(WorldGen, ScriptedTeachDrivesEveryPathClearOfEverything) {
  for (bool short_world : {false, true}) {
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
      const Scene scene = buildScene(gen(seed, short_world));
      for (double lookahead : {0.5, 1.0}) {
        TeachOptions o;
        o.lookahead = lookahead;
        o.footprint = Footprint{};
        const TeachResult r = runTeach(scene, o, [](const TeachFrame&) { return true; });
        EXPECT_TRUE(r.completed) << genAddress({seed, short_world});
        EXPECT_FALSE(r.collision.has_value()) << genAddress({seed, short_world}) << " touched " << r.collision->what;
        EXPECT_GE(r.min_clearance, 0.1) << genAddress({seed, short_world});
      }
    }
  }
}

// The 20 seeds of `make targets` hold easy and hard worlds alike: every feature the issue
// names occurs in several of them, and some worlds have none of the hard ones.
TEST(WorldGen, TwentySeedsSpanEasyAndHardWorlds) {
  std::map<std::string, int> count;
  int plain = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const WorldDesc w = gen(seed);
    std::printf("gen:%-3llu %s\n", static_cast<unsigned long long>(seed), w.features.c_str());
    for (const char* f : {"u-turn", "t-turn", "t-pass", "lockers@turn", "doors@turn", "bare", "low-texture", "dim",
                          "bright", "end:dead-end", "end:lockers", "end:doors"}) {
      count[f] += hasFeature(w, f) ? 1 : 0;
    }
    const bool hard = hasFeature(w, "u-turn") || hasFeature(w, "lockers@turn") || hasFeature(w, "doors@turn") ||
                      hasFeature(w, "bare") || hasFeature(w, "dim") || hasFeature(w, "bright") ||
                      hasFeature(w, "low-texture") || hasFeature(w, "end:lockers") || hasFeature(w, "end:doors");
    plain += hard ? 0 : 1;
  }
  for (const auto& [f, n] : count) std::printf("  %-13s %2d of 20\n", f.c_str(), n);
  std::printf("  no hard feature: %d of 20\n", plain);
  EXPECT_GE(count["u-turn"], 3);
  EXPECT_GE(count["t-turn"], 3);
  EXPECT_GE(count["t-pass"], 3);
  EXPECT_GE(count["lockers@turn"] + count["doors@turn"], 5);
  EXPECT_GE(count["bare"], 2);
  EXPECT_GE(count["dim"] + count["bright"], 4);
  EXPECT_GE(count["end:dead-end"], 4);
  EXPECT_GE(plain, 1);
  EXPECT_LE(plain, 10);
}

TEST(WorldGen, WorldFileReadsBackToTheSameWorld) {
  for (std::uint64_t seed : {1ull, 2ull, 3ull, 11ull}) {
    const WorldDesc w = gen(seed);
    const std::string yaml = worldToYaml(w);
    const WorldDesc back = loadWorldFromString(yaml, "gen.yaml");
    EXPECT_EQ(worldToYaml(back), yaml);
    const Scene a = buildScene(w);
    const Scene b = buildScene(back);
    ASSERT_EQ(a.patches.size(), b.patches.size());
    for (std::size_t i = 0; i < a.patches.size(); ++i) {
      EXPECT_EQ(a.patches[i].origin, b.patches[i].origin);
      EXPECT_EQ(a.patches[i].width, b.patches[i].width);
      EXPECT_EQ(a.patches[i].shade, b.patches[i].shade);
      EXPECT_EQ(a.patches[i].shade_du, b.patches[i].shade_du);
    }
    EXPECT_EQ(a.textures, b.textures);
    EXPECT_EQ(a.obstacles.size(), b.obstacles.size());
    EXPECT_EQ(back.routes.size(), w.routes.size());
    EXPECT_EQ(back.features, w.features);
  }
}

TEST(WorldGen, GenAddressWorksWhereverAWorldNameDoes) {
  EXPECT_EQ(findWorld("gen:3"), "gen:3");
  EXPECT_EQ(findWorld("gen:3:short"), "gen:3:short");
  EXPECT_EQ(worldToYaml(loadWorld(findWorld("gen:3"))), worldToYaml(gen(3)));
  EXPECT_EQ(loadWorld("gen:3:short").name, "gen:3:short");
  for (const char* bad : {"gen:", "gen:x", "gen:3:long", "gen:-1", "gen:3:short:x"}) {
    try {
      (void)findWorld(bad);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const core::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("gen:SEED"), std::string::npos) << e.what();
    }
  }
  EXPECT_FALSE(parseGenAddress("corridor").has_value());
}

// Every side branch and T-junction arm has a route into it, and the teach drives it.
TEST(WorldGen, RoutesLeadIntoBranchesAndArms) {
  int routes = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const WorldDesc w = gen(seed);
    for (const RouteDesc& r : w.routes) {
      ++routes;
      const Scene scene = buildScene(withRoute(w, r.name));
      const TeachResult t = runTeach(scene, {}, [](const TeachFrame&) { return true; });
      EXPECT_TRUE(t.completed) << genAddress({seed, false}) << " route " << r.name;
      EXPECT_FALSE(t.collision.has_value()) << genAddress({seed, false}) << " route " << r.name;
    }
    if (hasFeature(w, "t-pass")) {
      EXPECT_TRUE(std::any_of(w.routes.begin(), w.routes.end(), [](const RouteDesc& r) {
        return r.name.rfind("branch", 0) == 0;
      })) << genAddress({seed, false});
    }
  }
  EXPECT_GE(routes, 5);
  try {
    (void)withRoute(gen(1), "nowhere");
    ADD_FAILURE() << "an unknown route was accepted";
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("nowhere"), std::string::npos);
  }
}

}  // namespace
}  // namespace linenav::sim
