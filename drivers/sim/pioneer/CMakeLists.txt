# The simulated Pioneer (linenav::sim_pioneer): the controller's side of ARCOS on a pty
# or TCP, moving a sim::Unicycle.
linenav_add_library(NAME sim_pioneer FOLDER drivers/sim/pioneer
  SOURCES sim_pioneer.cpp open_robot.cpp
  PUBLIC_DEPS linenav::sim linenav::pioneer)
