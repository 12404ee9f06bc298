// SPDX-License-Identifier: MIT
// The map's graph and the intrinsics check; see map.hpp.
#include "linenav/pipeline/map/map.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "linenav/core/intrinsics_yaml.hpp"

namespace linenav::map {

int Map::addKeyImage(KeyImage key) {
  key.id = static_cast<int>(keys_.size());
  keys_.push_back(std::move(key));
  return keys_.back().id;
}

void Map::connect(int from, int to) {
  connect(Edge{from, to});
}

void Map::connect(Edge edge) {
  const int from = edge.from;
  const int to = edge.to;
  const int n = static_cast<int>(keys_.size());
  if (from < 0 || from >= n || to < 0 || to >= n) {
    throw MapError("map edge " + std::to_string(from) + " -> " + std::to_string(to) + ": key image id out of range [0, " +
                   std::to_string(n) + ")");
  }
  if (from == to) throw MapError("map edge " + std::to_string(from) + " -> " + std::to_string(to) + ": self loop");
  if (std::any_of(edges_.begin(), edges_.end(), [&](const Edge& e) { return e.from == from && e.to == to; })) {
    throw MapError("map edge " + std::to_string(from) + " -> " + std::to_string(to) + ": duplicate");
  }
  if (edge.route.empty())
    throw MapError("map edge " + std::to_string(from) + " -> " + std::to_string(to) + ": empty route name");
  edges_.push_back(std::move(edge));
}

void Map::renameRoute(const std::string& from, const std::string& to) {
  for (Edge& e : edges_) {
    if (e.route == from) e.route = to;
  }
}

int Map::appendKeyImage(KeyImage key) {
  const int previous_last = static_cast<int>(keys_.size()) - 1;
  const int id = addKeyImage(std::move(key));
  if (previous_last >= 0) connect(previous_last, id);
  return id;
}

int Map::next(int id) const noexcept {
  for (const Edge& e : edges_) {
    if (e.from == id) return e.to;
  }
  return -1;
}

int Map::previous(int id) const noexcept {
  for (const Edge& e : edges_) {
    if (e.to == id) return e.from;
  }
  return -1;
}

std::vector<int> Map::neighbours(int id) const {
  std::vector<int> out;
  for (const Edge& e : edges_) {
    if (e.from == id) out.push_back(e.to);
    if (e.to == id) out.push_back(e.from);
  }
  return out;
}

namespace {

bool close(double a, double b) { return std::abs(a - b) <= 1e-6 * std::max({1.0, std::abs(a), std::abs(b)}); }

}  // namespace

void checkIntrinsics(const core::Intrinsics& map, const core::Intrinsics& camera, const std::string& where) {
  auto fail = [&](const std::string& field, double in_map, double in_camera) {
    std::ostringstream s;
    s << where << ": intrinsics." << field << " = " << in_map << " in the map but " << in_camera
      << " for the camera: the map was built with a different camera calibration";
    throw MapError(s.str());
  };
  if (map.width != camera.width) fail("width", map.width, camera.width);
  if (map.height != camera.height) fail("height", map.height, camera.height);
  if (!close(map.fx, camera.fx)) fail("fx", map.fx, camera.fx);
  if (!close(map.fy, camera.fy)) fail("fy", map.fy, camera.fy);
  if (!close(map.cx, camera.cx)) fail("cx", map.cx, camera.cx);
  if (!close(map.cy, camera.cy)) fail("cy", map.cy, camera.cy);
  for (std::size_t i = 0; i < core::kDistortionNames.size(); ++i) {
    if (!close(map.distortion[i], camera.distortion[i]))
      fail(core::kDistortionNames[i], map.distortion[i], camera.distortion[i]);
  }
}

std::vector<double> arcFromKeyPoses(const Map& map) {
  std::vector<double> arc;
  arc.reserve(map.size());
  for (const KeyImage& k : map.keyImages()) {
    if (!k.pose) return {};
    const double step =
        arc.empty() ? 0.0 : std::hypot(k.pose->x - map.key(k.id - 1).pose->x, k.pose->y - map.key(k.id - 1).pose->y);
    arc.push_back((arc.empty() ? 0.0 : arc.back()) + step);
  }
  return arc;
}

const char* toString(features::DescriptorKind kind) noexcept {
  switch (kind) {
    case features::DescriptorKind::OpenCvLbd: return "opencv_lbd";
    case features::DescriptorKind::FastLbd: return "fast_lbd";
  }
  return "unknown";
}

}  // namespace linenav::map
