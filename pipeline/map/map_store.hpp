// The map on disk (DESIGN.md, "Data on disk"):
//
//   MAP/map.yaml               format, version, intrinsics, parameters, key images, edges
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
// map.yaml records each file's size and FNV-1a 64 checksum; load refuses a file whose size
// or checksum differs, naming the file and the map.yaml field.
//
// Save is atomic: everything is written into a temporary directory next to the target,
// each file and the directories are fsynced, then the directory is renamed into place (an
// existing map is swapped out with renameat2(RENAME_EXCHANGE) and removed afterwards), so a
// crash leaves either the old map or the new one, never a mixture.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>

#include "linenav/pipeline/map/map.hpp"

namespace linenav::map {

inline constexpr int kMapFormatVersion = 1;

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

// FNV-1a 64 over the bytes.
[[nodiscard]] std::uint64_t fnv1a64(std::span<const std::uint8_t> bytes) noexcept;

}  // namespace linenav::map
