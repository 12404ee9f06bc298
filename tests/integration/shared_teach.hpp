// SPDX-License-Identifier: MIT
// One teach per built-in world for all the closed-loop tests of that world (make test's
// budget): the CTest fixture `teach.<world>` (teach_fixture_test.cpp) drives the teach once,
// feeds every frame to two map builders - the defaults' and `profile: paper`'s - and writes
// both maps with the taught trajectory under $LINENAV_TEACH_DIR/<world>/{default,paper}. The
// tests that require the fixture (tests/integration/CMakeLists.txt) get LINENAV_TEACH_DIR in
// their environment and load the teach from there; run by hand without it, a test teaches
// for itself exactly as the fixture does. The teach is deterministic (rendered frames, the
// builder's own RANSAC seed), so both ways give the same map; the fixture checks that the
// saved teach reads back identical.
//
// teach.txt (text, one record a line): "linenav-teach 1", then "frames N", "length_m L",
// "completed 0|1", "collision -|WHAT", "poses N", then N lines "x y theta" (%.17g, exact).
#pragma once

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>

#include "linenav/core/profile.hpp"
#include "linenav/pipeline/map/map_store.hpp"
#include "linenav/pipeline/map/sim_loop/closed_loop.hpp"

namespace linenav::sim_loop::testing {

// The builder options of each profile's teach, as the tests used them before the fixture.
inline map::MapBuilderOptions teachBuilder(const std::string& profile) {
  map::MapBuilderOptions b =
      profile == "paper" ? map::MapBuilderOptions::fromConfig(core::profileBase("paper")) : TeachOptions{}.builder;
  b.keep_images = false;
  return b;
}

// $LINENAV_TEACH_DIR/<world>/<profile>, or nothing when the variable is unset.
inline std::optional<std::filesystem::path> sharedTeachDir(const std::string& world, const std::string& profile) {
  const char* root = std::getenv("LINENAV_TEACH_DIR");
  if (root == nullptr || *root == '\0') return std::nullopt;
  return std::filesystem::path(root) / world / profile;
}

inline void saveTeach(const TeachResult& t, const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  map::saveMap(t.map, dir / "map", map::SaveOptions{.images = false});
  const std::filesystem::path file = dir / "teach.txt";
  const std::filesystem::path tmp = dir / "teach.txt.tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw std::runtime_error(tmp.string() + ": cannot write");
    char line[128];
    out << "linenav-teach 1\nframes " << t.frames << "\n";
    std::snprintf(line, sizeof line, "length_m %.17g\n", t.length_m);
    out << line << "completed " << (t.completed ? 1 : 0) << "\n";
    out << "collision " << (t.collision ? t.collision->what : std::string("-")) << "\n";
    out << "poses " << t.trajectory.size() << "\n";
    for (const core::Pose2& p : t.trajectory) {
      std::snprintf(line, sizeof line, "%.17g %.17g %.17g\n", p.x, p.y, p.theta);
      out << line;
    }
    out.flush();
    if (!out) throw std::runtime_error(tmp.string() + ": write failed");
  }
  std::filesystem::rename(tmp, file);
}

inline TeachResult loadTeach(const std::filesystem::path& dir) {
  const std::filesystem::path file = dir / "teach.txt";
  std::ifstream in(file);
  if (!in) {
    throw std::runtime_error(file.string() +
                             ": no shared teach here (the fixture teach.<world> did not run or failed; unset "
                             "LINENAV_TEACH_DIR to teach in the test itself)");
  }
  TeachResult t;
  auto expect = [&](const std::string& key) {
    std::string k;
    in >> k;
    if (!in || k != key) throw std::runtime_error(file.string() + ": expected '" + key + "', got '" + k + "'");
  };
  int version = 0;
  expect("linenav-teach");
  in >> version;
  if (version != 1) throw std::runtime_error(file.string() + ": unknown version " + std::to_string(version));
  expect("frames");
  in >> t.frames;
  expect("length_m");
  in >> t.length_m;
  int completed = 0;
  expect("completed");
  in >> completed;
  t.completed = completed != 0;
  expect("collision");
  std::string what;
  in >> std::ws;
  std::getline(in, what);
  if (what != "-") t.collision = sim::Collision{what, 0.0};
  std::size_t poses = 0;
  expect("poses");
  in >> poses;
  for (std::size_t i = 0; i < poses; ++i) {
    core::Pose2 p;
    in >> p.x >> p.y >> p.theta;
    t.trajectory.push_back(p);
  }
  if (!in || static_cast<int>(poses) != t.frames)
    throw std::runtime_error(file.string() + ": truncated or inconsistent");
  t.map = map::loadMap(dir / "map", map::LoadOptions{.camera = std::nullopt, .images = false});
  return t;
}

// The teach of `world` with `profile`'s builder: from the fixture when LINENAV_TEACH_DIR is
// set, else taught here. `source` says which, for the log.
inline TeachResult sharedTeach(const std::string& world_name, const sim::WorldDesc& world, const core::Intrinsics& K,
                               const sim::CameraMount& mount, const std::string& profile,
                               std::string* source = nullptr) {
  if (const auto dir = sharedTeachDir(world_name, profile)) {
    if (source) *source = "shared teach " + dir->string();
    return loadTeach(*dir);
  }
  TeachOptions o;
  o.builder = teachBuilder(profile);
  if (source) *source = "taught here";
  return teach(world, K, mount, o);
}

}  // namespace linenav::sim_loop::testing
