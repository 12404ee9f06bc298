# SPDX-License-Identifier: MIT
# USB devices: the gamepad that drives the robot in teach mode and carries the e-stop.
linenav_add_library(NAME usb FOLDER drivers/usb
  SOURCES gamepad_report.cpp teleop.cpp gamepad.cpp gamepad_supervisor.cpp libusb_gamepad.cpp
  PUBLIC_DEPS linenav::core
  PRIVATE_DEPS PkgConfig::LIBUSB)
