// SPDX-License-Identifier: MIT
// The world generator's builder (internal to world_gen*.cpp): it dresses a plan with walls
// and their styles, the things on and along the walls (world_gen_dressing.cpp), lights,
// floors, lighting zones, the path and the routes (world_gen.cpp).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "linenav/drivers/sim/world_gen.hpp"
#include "linenav/drivers/sim/world_gen_layout.hpp"

namespace linenav::sim::gen {

struct Poster {
  double w, h;
};
// ISO paper sizes, portrait and landscape, and a notice board.
constexpr Poster kPosters[] = {{0.21, 0.297}, {0.297, 0.42}, {0.42, 0.594}, {0.594, 0.841},
                               {0.297, 0.21}, {0.42, 0.297}, {0.594, 0.42}, {0.841, 0.594}};

class Builder {
 public:
  Builder(const Plan& plan, Rng& rng, const GenOptions& options) : plan_(plan), rng_(rng), options_(options) {}

  WorldDesc build();

 private:
  void drawStyles();
  void makeWalls();
  int findWall(const Eigen::Vector2d& point, const Eigen::Vector2d& normal, double* s) const;
  // A row of n identical things along the wall from world point `start` in direction `dir`
  // (a unit axis vector along the wall). Returns how many fitted.
  int lockerRow(const Eigen::Vector2d& start, const Eigen::Vector2d& dir, const Eigen::Vector2d& normal, int n,
                const std::string& id);
  int doorRow(const Eigen::Vector2d& start, const Eigen::Vector2d& dir, const Eigen::Vector2d& normal, int n,
              double pitch);
  void turnFeatures();
  void endWalls();
  void fillWalls();
  void addLights();
  void addLighting();
  void addFloors();
  void addPathAndRoutes();
  // Where the repeats start (the first 3.5 m of the first leg): nothing stands out from the
  // walls there, so an offset start is never placed in a cabinet.
  [[nodiscard]] bool inStartZone(const Eigen::Vector2d& p) const {
    const Leg& leg = plan_.legs.front();
    const Eigen::Vector2d r = p - vec(leg.a);
    return std::abs(r.dot(unit((leg.dir + 1) % 4))) <= metres(leg.width) / 2 + 0.01 && r.dot(unit(leg.dir)) <= 3.5;
  }
  [[nodiscard]] double clearWidthOf(int wall) const {
    return styles_[static_cast<std::size_t>(walls_[static_cast<std::size_t>(wall)].rect)].width;
  }

  const Plan& plan_;
  Rng& rng_;
  GenOptions options_;
  WorldDesc world_;
  std::vector<Style> styles_;  // one per rectangle
  std::vector<WallBuild> walls_;
  double wall_height_ = 2.6;
  std::uint32_t locker_seed_ = 0;
  int bare_leg_ = -1;
  bool lockers_at_turn_ = false;
  bool doors_at_turn_ = false;
  std::vector<std::string> features_;
};

}  // namespace linenav::sim::gen
