// SPDX-License-Identifier: MIT
// The process-wide pose channel used by `sim:WORLD` cameras.
#include "linenav/drivers/sim/pose_channel.hpp"

namespace linenav::sim {

PoseChannel& defaultPoseChannel() noexcept {
  static PoseChannel channel;
  return channel;
}

}  // namespace linenav::sim
