# The runtime: stages and their wiring, the watchdog, the status snapshot and the control
# socket (linenav::pipeline).
file(GLOB runtime_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
linenav_add_library(NAME pipeline FOLDER pipeline/runtime
  SOURCES ${runtime_sources}
  PUBLIC_DEPS linenav::core linenav::control linenav::camera linenav::pioneer linenav::map linenav::features
              linenav::sim linenav::sim_pioneer linenav::usb
              nlohmann_json::nlohmann_json
  PRIVATE_DEPS PkgConfig::SYSTEMD)
