# SPDX-License-Identifier: MIT
# linenavctl needs only the control socket's client (no OpenCV, no pipeline).
linenav_add_executable(NAME linenavctl INSTALL SOURCES main.cpp DEPS linenav::control_client CLI11::CLI11)
