// SPDX-License-Identifier: MIT
// The map of a taught path (Sec. II-C, Fig. 2): key images with their line features, the
// adjacency graph that orders them, and the intrinsics and parameters it was built with.
//
// Guarantees:
// - Key image ids are their indices in keyImages(), 0..size()-1, in the order they were
//   added (teach order).
// - The graph is directed (teach direction) and may branch; the paper's linear map is the
//   special case where every key image has at most one successor and one predecessor.
//   next()/previous() follow the first edge, which is all a linear map needs.
// - Every edge carries the name of the taught route it belongs to (kDefaultRoute for a
//   map built from one teach, and for maps written before routes had names); a route is a
//   chain of edges. A map of several routes is joined where their views match
//   (map_merge.hpp) and navigated along one planned route at a time (route_planner.hpp),
//   never along the graph as such: the Localizer and the Navigator see a linear view.
// - A Map holds no OpenCV state beyond cv::Mat buffers, so it can be moved between threads
//   before navigation starts; it is not modified while navigating.
#pragma once

#include <opencv2/core.hpp>

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "linenav/core/types.hpp"
#include "linenav/pipeline/features/features.hpp"

namespace linenav::map {

class MapError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What the map was built with; saved in map.yaml so a map explains itself.
struct MapParams {
  int min_three_view_matches = 30;  // Sec. II-C: 20 (map::SelectorParams says why 30)
  double min_inlier_ratio = 0.5;    // Sec. II-C
  features::DescriptorKind descriptor = features::DescriptorKind::FastLbd;
  double min_length_px = 20.0;      // extractor's shortest segment
  // Gaussian sigma (px) of the image the descriptors were computed on
  // (features::ExtractorOptions::describe_smoothing). A repeat must describe its frames alike
  // or they match poorly, so the Navigator takes it from the map. Maps written before the key
  // existed were described unsmoothed and load with 0.
  double describe_smoothing_px = 0.0;
  std::string source;               // recording or world the frames came from
};

// Where a route taught from a place of an existing map began: the key image of that map
// the first teach frame was localized at (initial localization, Sec. II-D), so that
// map_merge joins the new route there. Saved in map.yaml's `start` section.
struct RouteStart {
  std::string map;     // the map it was localized in (its directory, as given)
  int key_image = -1;  // I_k of that initial localization
  int matches = 0;     // its two-view matches
  bool operator==(const RouteStart&) const = default;
};

// The name of the route of a map built from a single teach.
inline constexpr const char* kDefaultRoute = "main";

struct KeyImage {
  int id = 0;
  int frame = 0;                     // index of the frame in the teach sequence
  double time_s = 0.0;               // capture time relative to the first frame
  std::optional<core::Pose2> pose;   // odometry or ground truth at capture, when known
  // Distance driven from the first teach frame to this one (m): the recording's odometry (or
  // ground truth) integrated over every frame, not only the key images. Absent when the
  // recording has no poses; maps written before the field load it from their key images'
  // poses (the polyline through them, a lower bound in turns) in loadMap.
  std::optional<double> arc_m;
  features::Features features;
  cv::Mat image;                     // 8-bit gray; may be empty (not stored)
};

struct Edge {
  int from = 0;
  int to = 0;
  std::string route = kDefaultRoute;  // the taught route this edge is part of
  // A join between two routes (map_merge.hpp) carries what the key images' own fields cannot
  // tell across two teach runs: the taught distance and time along it, and the pose of `to`
  // in the frame of `from` (each teach run's odometry has its own origin). Within one route
  // they are unset and come from the key images (graph.hpp, edgeLength).
  std::optional<double> length_m;
  std::optional<double> time_s;
  std::optional<core::Pose2> step;
  Edge() = default;
  Edge(int f, int t, std::string r = kDefaultRoute) : from(f), to(t), route(std::move(r)) {}
  bool operator==(const Edge& o) const {
    const auto same_pose = [](const std::optional<core::Pose2>& a, const std::optional<core::Pose2>& b) {
      return a.has_value() == b.has_value() && (!a || (a->x == b->x && a->y == b->y && a->theta == b->theta));
    };
    return from == o.from && to == o.to && route == o.route && length_m == o.length_m && time_s == o.time_s &&
           same_pose(step, o.step);
  }
};

class Map {
 public:
  Map() = default;
  Map(core::Intrinsics intrinsics, MapParams params) : intrinsics_(intrinsics), params_(std::move(params)) {}

  // Appends a key image, giving it the next id (returned).
  int addKeyImage(KeyImage key);
  // Throws MapError for an unknown id or a duplicate edge (same from and to).
  void connect(int from, int to);
  void connect(Edge edge);
  // Appends a key image and connects the previous last one to it (linear teach).
  int appendKeyImage(KeyImage key);

  [[nodiscard]] std::size_t size() const noexcept { return keys_.size(); }
  [[nodiscard]] bool empty() const noexcept { return keys_.empty(); }
  [[nodiscard]] const KeyImage& key(int id) const { return keys_.at(static_cast<std::size_t>(id)); }
  [[nodiscard]] KeyImage& key(int id) { return keys_.at(static_cast<std::size_t>(id)); }
  [[nodiscard]] const std::vector<KeyImage>& keyImages() const noexcept { return keys_; }
  [[nodiscard]] const std::vector<Edge>& edges() const noexcept { return edges_; }

  // First successor / predecessor of a key image in the graph, -1 if none.
  [[nodiscard]] int next(int id) const noexcept;
  [[nodiscard]] int previous(int id) const noexcept;
  // Key images adjacent to id in either direction.
  [[nodiscard]] std::vector<int> neighbours(int id) const;

  [[nodiscard]] const core::Intrinsics& intrinsics() const noexcept { return intrinsics_; }
  [[nodiscard]] const MapParams& params() const noexcept { return params_; }
  void setParams(MapParams p) { params_ = std::move(p); }
  // Gives every edge of route `from` the name `to` (e.g. before a merge).
  void renameRoute(const std::string& from, const std::string& to);
  // Where the teach of this map's route began in another map (nullopt: not localized).
  [[nodiscard]] const std::optional<RouteStart>& start() const noexcept { return start_; }
  void setStart(std::optional<RouteStart> s) { start_ = std::move(s); }

 private:
  core::Intrinsics intrinsics_;
  MapParams params_;
  std::vector<KeyImage> keys_;
  std::vector<Edge> edges_;
  std::optional<RouteStart> start_;
};

// Throws MapError when `camera` differs from the map's intrinsics (size exactly; focal
// lengths, principal point and distortion within a relative 1e-6), naming the field.
void checkIntrinsics(const core::Intrinsics& map, const core::Intrinsics& camera, const std::string& where);

[[nodiscard]] const char* toString(features::DescriptorKind kind) noexcept;

// The polyline length through the key images' poses up to each key image: what arc_m is
// filled with for a map written before it existed. Empty when a key image has no pose.
[[nodiscard]] std::vector<double> arcFromKeyPoses(const Map& map);

}  // namespace linenav::map
