// SPDX-License-Identifier: MIT
// The IBVS law exactly as the paper writes eq. (14), with the gains the hand-computed cases
// in these tests assume (lambda 0.5, h1 0.6, h2 0.4): no lateral term, no outlier rejection.
// A default IbvsParams is the shipped law (conf/linenavd.yaml), which adds both.
#pragma once

#include "linenav/control/ibvs_law.hpp"

namespace linenav::control {

[[nodiscard]] inline IbvsParams paperLaw() {
  IbvsParams p;
  p.lambda = 0.5;
  p.h1 = 0.6;
  p.h2 = 0.4;
  p.lateral_gain = 0.0;
  p.outlier_k = 0.0;
  return p;
}

}  // namespace linenav::control
