// SPDX-License-Identifier: MIT
// The one reader and writer of the intrinsics block of linenav's files (map.yaml,
// recording.yaml, recording.partial.yaml): what is written reads back to the same numbers,
// and a broken block is refused naming the key.
#include "linenav/core/intrinsics_yaml.hpp"

#include <gtest/gtest.h>

#include <string>

#include "linenav/core/config.hpp"

namespace linenav::core {
namespace {

Intrinsics sample() {
  Intrinsics k;
  k.width = 752;
  k.height = 480;
  k.fx = 461.6339291;
  k.fy = 460.1527762;
  k.cx = 363.0371378;
  k.cy = 248.1000912;
  k.distortion = {-0.2917, 0.08228, 5.333e-05, -1.578e-04, 0.0};
  return k;
}

std::string emit(const Intrinsics& k, ImageSize size) {
  YAML::Emitter y;
  y.SetDoublePrecision(17);
  y << YAML::BeginMap << YAML::Key << "intrinsics" << YAML::Value;
  writeIntrinsics(y, k, size);
  y << YAML::EndMap;
  return y.c_str();
}

std::string errorOf(const std::string& text, ImageSize size = ImageSize::inside) {
  try {
    YamlReader r = YamlReader::fromString(text, "t.yaml");
    (void)readIntrinsics(r.section("intrinsics"), size);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return {};
}

TEST(IntrinsicsYaml, WhatIsWrittenReadsBackToTheSameNumbers) {
  const Intrinsics k = sample();
  YamlReader r = YamlReader::fromString(emit(k, ImageSize::inside), "t.yaml");
  const Intrinsics back = readIntrinsics(r.section("intrinsics"));
  EXPECT_EQ(back.width, k.width);
  EXPECT_EQ(back.height, k.height);
  EXPECT_EQ(back.fx, k.fx);
  EXPECT_EQ(back.fy, k.fy);
  EXPECT_EQ(back.cx, k.cx);
  EXPECT_EQ(back.cy, k.cy);
  EXPECT_EQ(back.distortion, k.distortion);
}

TEST(IntrinsicsYaml, WithTheSizeApartTheBlockHoldsNoSizeAndKeepsTheOneGiven) {
  const std::string text = emit(sample(), ImageSize::apart);
  EXPECT_EQ(text.find("width"), std::string::npos) << text;
  YamlReader r = YamlReader::fromString(text, "t.yaml");
  Intrinsics into;
  into.width = 320;
  into.height = 240;
  const Intrinsics back = readIntrinsics(r.section("intrinsics"), ImageSize::apart, into);
  EXPECT_EQ(back.width, 320);
  EXPECT_EQ(back.height, 240);
  EXPECT_EQ(back.fx, sample().fx);
  // The size inside a block that keeps it apart is a key too many.
  EXPECT_NE(errorOf(emit(sample(), ImageSize::inside), ImageSize::apart).find("width"), std::string::npos);
}

TEST(IntrinsicsYaml, ABrokenBlockIsRefusedNamingTheKey) {
  const std::string good =
      "intrinsics: {width: 640, height: 480, fx: 500, fy: 500, cx: 319.5, cy: 239.5, "
      "distortion: {k1: 0, k2: 0, p1: 0, p2: 0, k3: 0}}\n";
  EXPECT_EQ(errorOf(good), "");
  const auto with = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    t.replace(t.find(from), from.size(), to);
    return errorOf(t);
  };
  EXPECT_NE(with("fx: 500", "fx: -500").find("fx"), std::string::npos);
  EXPECT_NE(with("fy: 500", "fy: .nan").find("fy"), std::string::npos);
  EXPECT_NE(with("cx: 319.5", "cx: .inf").find("cx"), std::string::npos);
  EXPECT_NE(with("width: 640", "width: 0").find("width"), std::string::npos);
  EXPECT_NE(with("height: 480", "height: 20000").find("height"), std::string::npos);
  EXPECT_NE(with("k1: 0", "k1: .inf").find("k1"), std::string::npos);
  EXPECT_NE(with("k3: 0", "k3: 0, k4: 0.1").find("k4"), std::string::npos) << "a coefficient we do not model";
  EXPECT_NE(with("cy: 239.5, ", "").find("cy"), std::string::npos) << "missing";
}

}  // namespace
}  // namespace linenav::core
