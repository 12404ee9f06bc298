# SPDX-License-Identifier: MIT
get_property(all_libs GLOBAL PROPERTY LINENAV_LIBRARIES)
linenav_add_executable(NAME linenavd INSTALL SOURCES main.cpp
  DEPS linenav::pipeline linenav::sim_pioneer ${all_libs} CLI11::CLI11 PkgConfig::SYSTEMD)
