// SPDX-License-Identifier: MIT
// The pinhole camera most tests use: 640x480, fx = fy = 500 px, principal point at the image
// centre, no distortion.
#pragma once

#include "linenav/core/types.hpp"

namespace linenav::test {

[[nodiscard]] inline core::Intrinsics testIntrinsics() {
  core::Intrinsics K;
  K.width = 640;
  K.height = 480;
  K.fx = 500.0;
  K.fy = 500.0;
  K.cx = 319.5;
  K.cy = 239.5;
  return K;
}

}  // namespace linenav::test
