# SPDX-License-Identifier: MIT
# The simulated Pioneer (linenav::sim_pioneer): the controller's side of ARCOS on a pty
# or TCP, moving a sim::Unicycle, with its sonar hearing the world.
linenav_add_library(NAME sim_pioneer FOLDER drivers/sim/pioneer
  SOURCES sim_pioneer.cpp sim_sonar.cpp open_robot.cpp
  PUBLIC_DEPS linenav::sim linenav::pioneer)
# The simulated bench (linenav::sim_bench): the simulated Pioneer behind the real driver
# plus the simulated camera following it, shared by linenavd and `linenav profile`.
linenav_add_library(NAME sim_bench FOLDER drivers/sim/pioneer
  SOURCES sim_bench.cpp
  PUBLIC_DEPS linenav::sim_pioneer linenav::sim_camera)
