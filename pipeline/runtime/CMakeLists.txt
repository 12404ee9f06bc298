# SPDX-License-Identifier: MIT
# The runtime: stages and their wiring, the watchdog, the status snapshot and the control
# socket (linenav::pipeline).
#
# The control socket's client, the status snapshot and the fault names are a library of
# their own (linenav::control_client: nlohmann_json and POSIX only, no OpenCV), so that
# linenavctl and other clients do not load the pipeline.
set(client_sources control_client.cpp status.cpp fault.cpp view_client.cpp)
linenav_add_library(NAME control_client FOLDER pipeline/runtime
  SOURCES ${client_sources}
  PUBLIC_DEPS nlohmann_json::nlohmann_json)

file(GLOB runtime_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER runtime_sources EXCLUDE REGEX "/profile[^/]*\\.cpp$")
list(FILTER runtime_sources EXCLUDE REGEX "/(control_client|status|fault|view_client)\\.cpp$")
linenav_add_library(NAME pipeline FOLDER pipeline/runtime
  SOURCES ${runtime_sources}
  PUBLIC_DEPS linenav::control_client linenav::core linenav::control linenav::camera linenav::devices
              linenav::pioneer linenav::map linenav::features linenav::usb
              nlohmann_json::nlohmann_json
  PRIVATE_DEPS PkgConfig::SYSTEMD opencv_imgproc opencv_imgcodecs)

# The deadline profile (linenav::profile, `linenav profile`): the report and its formats,
# and the run against the simulated bench, which the daemon's library does not need.
linenav_add_library(NAME profile FOLDER pipeline/runtime
  SOURCES profile.cpp profile_run.cpp
  PUBLIC_DEPS linenav::pipeline nlohmann_json::nlohmann_json
  PRIVATE_DEPS linenav::sim_loop linenav::sim_bench opencv_imgproc opencv_imgcodecs)
