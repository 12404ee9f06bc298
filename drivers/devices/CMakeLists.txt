# SPDX-License-Identifier: MIT
# Devices behind one factory (linenav::devices): the registry of address schemes, the real
# drivers' registration, openDevices() and the address checks `linenavd --check` runs.
linenav_add_library(NAME devices FOLDER drivers/devices
  SOURCES devices.cpp check.cpp
  PUBLIC_DEPS linenav::core linenav::camera linenav::pioneer linenav::usb)
# The simulated devices' registration (linenav::devices_sim): the only library outside
# drivers/sim that links the simulator. Executables link it; libraries never do.
linenav_add_library(NAME devices_sim FOLDER drivers/devices
  SOURCES simulated.cpp
  PUBLIC_DEPS linenav::devices linenav::sim_pioneer
  PRIVATE_DEPS linenav::sim_bench linenav::sim_camera linenav::sim)
