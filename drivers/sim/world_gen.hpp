// SPDX-License-Identifier: MIT
// Seeded world generator: plausible office, school and hospital corridors with a taught path
// through them, so navigation is measured in buildings nobody tuned it in.
//
// A world is a chain of straight corridor legs (1.5-3 m wide, 2.5-3.1 m high) joined by
// right-angle turns: plain corners, T-junctions where the path turns (the other arm a dead
// end) and U-turns (two turns the same way a few metres apart). Legs may pass side branches
// (T-junctions the path drives straight through, each branch a dead end) and the path ends
// in a dead end or part-way along a corridor. Along the walls: doors (0.8-1 m x 2-2.1 m),
// posters from A4 to A1, notice boards, radiators, cabinets; at some turns a row of identical
// lockers or identical doors; some legs are long bare stretches or low-texture painted
// walls; lighting zones dim or brighten parts of a leg. Walls are plaster, paint, blockwork
// or ceramic tiles; floors tiles or sheet vinyl. The features are drawn with fixed odds from
// the seed alone, before and independently of any navigation result.
//
// Guarantees:
// - The same options give the same WorldDesc on every machine (integer millimetre layout,
//   own random draws, no std:: distributions).
// - Every generated world passes its own checks before it is returned: corridors that are
//   not joined keep >= 0.3 m of wall between them, and the scripted teach (pure pursuit with
//   look-ahead 0.5 and 1 m) drives the whole path with the Pioneer's footprint >= 0.1 m and
//   the collision disc >= 0.03 m from every wall and object. A draw that fails is redrawn.
// - world.features lists what the world contains, as space-separated tokens:
//   turns:N, u-turn, t-turn, t-pass, lockers@turn, doors@turn, end:dead-end, end:lockers,
//   end:doors, bare:LENm, low-texture, dim, bright, floor:vinyl|floor:tiles, widths:A-B,
//   length:LENm; world.routes holds one route into every side branch and T-junction arm
//   ("branchK", "armK": from 2 m before the junction to 0.8 m before that dead end's wall).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "linenav/drivers/sim/world.hpp"

namespace linenav::sim {

struct GenOptions {
  std::uint64_t seed = 1;
  // 9-16 m of path with one or two turns instead of 18-45 m with one to four: for tests
  // that must be quick. A short world is drawn from its own stream, not cut from the long one.
  bool short_world = false;
  bool operator==(const GenOptions&) const = default;
};

// World addresses: "gen:SEED" or "gen:SEED:short" (SEED a decimal integer). nullopt when the
// name does not start with "gen:"; a core::ConfigError naming the address and the expected
// form when it does but does not parse.
[[nodiscard]] std::optional<GenOptions> parseGenAddress(const std::string& name);
[[nodiscard]] std::string genAddress(const GenOptions& options);

// Generates the world (a few tens of milliseconds; throws std::runtime_error if no draw passes
// the checks, which no seed has done).
[[nodiscard]] WorldDesc generateWorld(const GenOptions& options);

// world.features split into tokens.
[[nodiscard]] std::vector<std::string> featureTokens(const WorldDesc& world);
// True when a token equals `name` or starts with `name:`.
[[nodiscard]] bool hasFeature(const WorldDesc& world, const std::string& name);

}  // namespace linenav::sim
