// SPDX-License-Identifier: MIT
// The map on disk (DESIGN.md, "Data on disk"):
//
//   MAP/map.yaml               format, version, manifest, intrinsics, parameters, key
//                              images, edges, then the seal (core/durable_file.hpp)
//   MAP/keys/NNNNNN.lines      per key image: its segments' endpoints and descriptors
//   MAP/keys/NNNNNN.png        per key image: the image (optional)
//
// .lines layout (little-endian): "LNVLINES" magic, u32 version (1), u32 segment count,
// u32 descriptor kind (0 OpenCV LBD, 1 FastLbd), u32 descriptor bytes per segment,
// i32 image width, i32 image height, then per segment four f32 (a.x a.y b.x b.y, px), then
// the descriptor rows. The segment geometry (rho, theta, normalized endpoints) is recomputed
// on load from the endpoints and the map's intrinsics by features::makeSegment, the same
// function the extractor uses, so a loaded map matches the one that was saved.
//
// Nothing is misread (format version 2 and 3):
// - map.yaml is sealed: its last lines hold the FNV-1a 64 of each top-level section and of
//   the whole file above them. One changed byte, a truncation (at an entry boundary or not)
//   or appended data is refused, naming the section that changed. The seal is generic:
//   fields added to map.yaml are covered without a change here.
// - manifest: {key_images: N, edges: E, blobs: [{file, bytes, fnv1a64}, ...]} lists every
//   file of the map once; key images name their files (lines:, image:) by those names. Load
//   refuses counts that differ from what map.yaml lists, a name that is not listed, a listed
//   file nothing refers to, and a blob whose name is absolute or leaves the directory, that
//   is not a regular file reached without symbolic links (lstat: no /dev/zero, no FIFO) or
//   whose size differs from the recorded one, before reading it; then its checksum.
// - Format version 3 adds routes (map.hpp): each edge names its route and a join between two
//   routes carries its length_m, time_s and step (the pose of `to` in `from`'s frame); an
//   optional `start` section says where a route's teach was localized in another map. Key
//   images' arc_m count along their own route, so the check that it never decreases runs
//   along each route's edges. Version 2 maps (sealed, no route names) load as the single
//   route kDefaultRoute, unchanged otherwise; saving writes version 3.
// - Maps of format version 1 (no seal, no manifest) are refused with the command that
//   rebuilds them from their recording: a map is derived data, rebuilt in a minute, and a
//   version-1 file cannot be told from a damaged one.
//
// Save is atomic: everything is written into a temporary directory next to the target
// (.NAME.tmp-PID-RANDOM), each file and the directories are fsynced, then the directory is
// renamed into place (an existing map is swapped out with renameat2(RENAME_EXCHANGE) and
// removed afterwards), so a crash leaves either the old map or the new one, never a mixture.
// Temporary directories a killed save left behind are removed by the next save of the same
// map when they are older than it and their process is gone.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>

#include "linenav/pipeline/map/map.hpp"

namespace linenav::map {

inline constexpr int kMapFormatVersion = 3;

struct SaveOptions {
  bool images = true;  // write the key images that have one
};

struct LoadOptions {
  std::optional<core::Intrinsics> camera;  // refuse a map built for other intrinsics
  bool images = true;                      // read the key image PNGs when present
};

// Throws MapError naming the path on any I/O failure; never leaves a half-written target.
void saveMap(const Map& map, const std::filesystem::path& dir, const SaveOptions& options = {});

// Throws MapError (or core::ConfigError for map.yaml syntax and fields) naming the file and
// the field at fault.
[[nodiscard]] Map loadMap(const std::filesystem::path& dir, const LoadOptions& options = {});

// One key image as map.yaml lists it, with its image when the map stores one (empty
// otherwise): for a viewer that shows key images without loading the whole map.
struct StoredKeyImage {
  cv::Mat image;  // 8-bit grey
  int frame = 0;
  int segments = 0;
};
// Reads key image `id` of the map in `dir` with loadMap's checks: map.yaml's seal, the image
// listed in the manifest, a regular file inside the map of the recorded size and checksum.
// Throws MapError naming the file and field at fault.
[[nodiscard]] StoredKeyImage readKeyImage(const std::filesystem::path& dir, int id);

// FNV-1a 64 over the bytes.
[[nodiscard]] std::uint64_t fnv1a64(std::span<const std::uint8_t> bytes) noexcept;

}  // namespace linenav::map
