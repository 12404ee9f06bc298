# SPDX-License-Identifier: MIT
# The simulated camera (linenav::sim_camera): a camera::Camera rendering the simulated world,
# and teach runs recorded through it. The stand-in depends on the camera interface, never the
# other way round: linenav::camera knows nothing of the simulator.
linenav_add_library(NAME sim_camera FOLDER drivers/sim/camera
  SOURCES sim_camera.cpp
  PUBLIC_DEPS linenav::sim linenav::camera)
