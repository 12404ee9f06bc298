# SPDX-License-Identifier: MIT
# Teach and repeat in the simulated world through linenav::Navigator (linenav::sim_loop):
# shared by `linenav demo` and the closed-loop integration tests.
linenav_add_library(NAME sim_loop FOLDER pipeline/map/sim_loop
  SOURCES closed_loop.cpp
  PUBLIC_DEPS linenav::map linenav::sim
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs)
