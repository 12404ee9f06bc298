// SPDX-License-Identifier: MIT
// The intrinsics block of linenav's files; see intrinsics_yaml.hpp.
#include "linenav/core/intrinsics_yaml.hpp"

namespace linenav::core {

void writeIntrinsics(YAML::Emitter& y, const Intrinsics& k, ImageSize size) {
  y << YAML::BeginMap;
  if (size == ImageSize::inside) {
    y << YAML::Key << "width" << YAML::Value << k.width << YAML::Key << "height" << YAML::Value << k.height;
  }
  y << YAML::Key << "fx" << YAML::Value << k.fx << YAML::Key << "fy" << YAML::Value << k.fy;
  y << YAML::Key << "cx" << YAML::Value << k.cx << YAML::Key << "cy" << YAML::Value << k.cy;
  y << YAML::Key << "distortion" << YAML::Value << YAML::Flow << YAML::BeginMap;
  for (std::size_t i = 0; i < kDistortionNames.size(); ++i) {
    y << YAML::Key << kDistortionNames[i] << YAML::Value << k.distortion[i];
  }
  y << YAML::EndMap << YAML::EndMap;
}

void readImageSize(YamlReader& r, Intrinsics& k) {
  r.require("width", k.width, inRange(1, 16384));
  r.require("height", k.height, inRange(1, 16384));
}

Intrinsics readIntrinsics(YamlReader section, ImageSize size, Intrinsics into) {
  Intrinsics k = into;
  if (size == ImageSize::inside) readImageSize(section, k);
  section.require("fx", k.fx, greaterThan(0.0));
  section.require("fy", k.fy, greaterThan(0.0));
  section.require("cx", k.cx);
  section.require("cy", k.cy);
  YamlReader d = section.section("distortion");
  for (std::size_t i = 0; i < kDistortionNames.size(); ++i) d.get(kDistortionNames[i], k.distortion[i]);
  d.finish();
  section.finish();
  return k;
}

}  // namespace linenav::core
