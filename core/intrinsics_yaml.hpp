// SPDX-License-Identifier: MIT
// The camera intrinsics as linenav's own files hold them (map.yaml, recording.yaml,
// recording.partial.yaml): one YAML map
//   {width, height, fx, fy, cx, cy, distortion: {k1, k2, p1, p2, k3}}
// written and read here only. A file that keeps the image size elsewhere (recording.yaml's
// resolution) leaves width and height out of the map (ImageSize::apart) and reads them with
// readImageSize. Calibration files from other tools are read by camera::readCalibration.
//
// Reading checks what every consumer relies on: width and height in [1, 16384], fx and fy
// > 0, every number finite; a problem is a ConfigError naming the file, line and key.
#pragma once

#include <yaml-cpp/yaml.h>

#include <array>

#include "linenav/core/types.hpp"
#include "linenav/core/yaml_reader.hpp"

namespace linenav::core {

// The names of Intrinsics::distortion's coefficients, in its order (OpenCV's).
inline constexpr std::array<const char*, 5> kDistortionNames{"k1", "k2", "p1", "p2", "k3"};

enum class ImageSize : bool { inside, apart };

// Emits the map as the value of the current key.
void writeIntrinsics(YAML::Emitter& y, const Intrinsics& k, ImageSize size = ImageSize::inside);
// Reads that map from its section and finishes it (unknown keys are errors). With
// ImageSize::apart width and height keep the values `into` has.
[[nodiscard]] Intrinsics readIntrinsics(YamlReader section, ImageSize size = ImageSize::inside, Intrinsics into = {});
// Reads width and height from `r` (not finished: they share their map with other keys).
void readImageSize(YamlReader& r, Intrinsics& k);

}  // namespace linenav::core
