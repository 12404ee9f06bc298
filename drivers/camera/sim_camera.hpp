// Transitional: the simulated camera moved to drivers/sim/camera (the camera library no
// longer depends on the simulator). Only pipeline/runtime/daemon.cpp still includes this
// path; delete this file when the daemon opens its devices through drivers/devices.
#pragma once

#include "linenav/drivers/sim/camera/sim_camera.hpp"
