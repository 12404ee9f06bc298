# The runtime: stages and their wiring, the watchdog, the status snapshot and the control
# socket (linenav::pipeline).
file(GLOB runtime_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER runtime_sources EXCLUDE REGEX "/profile[^/]*\\.cpp$")
linenav_add_library(NAME pipeline FOLDER pipeline/runtime
  SOURCES ${runtime_sources}
  PUBLIC_DEPS linenav::core linenav::control linenav::camera linenav::pioneer linenav::map linenav::features
              linenav::sim linenav::sim_bench linenav::usb
              nlohmann_json::nlohmann_json
  PRIVATE_DEPS PkgConfig::SYSTEMD)

# The deadline profile (linenav::profile, `linenav profile`): the report and its formats,
# and the run against the simulated bench, which the daemon's library does not need.
linenav_add_library(NAME profile FOLDER pipeline/runtime
  SOURCES profile.cpp profile_run.cpp
  PUBLIC_DEPS linenav::pipeline nlohmann_json::nlohmann_json
  PRIVATE_DEPS linenav::sim_loop linenav::sim_bench opencv_imgproc opencv_imgcodecs)
