# SPDX-License-Identifier: MIT
install(PROGRAMS install-deps DESTINATION ${CMAKE_INSTALL_DATADIR}/linenav)

# The `linenav` tool: each tools/linenav/cmd_<name>.cpp defines
#   void linenav::tools::register_<name>(CLI::App&)
# and is picked up here, so adding a subcommand touches no shared file.
file(GLOB command_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/linenav/cmd_*.cpp)
list(SORT command_sources)
set(declarations "")
set(calls "")
foreach(src IN LISTS command_sources)
  get_filename_component(stem ${src} NAME_WE)
  string(REGEX REPLACE "^cmd_" "" name ${stem})
  string(APPEND declarations "void register_${name}(CLI::App& app);\n")
  string(APPEND calls "  register_${name}(app);\n")
endforeach()
configure_file(linenav/commands.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/linenav_commands.cpp @ONLY)

get_property(all_libs GLOBAL PROPERTY LINENAV_LIBRARIES)
linenav_add_executable(NAME linenav INSTALL
  SOURCES linenav/main.cpp linenav/plot.cpp ${command_sources} ${CMAKE_CURRENT_BINARY_DIR}/linenav_commands.cpp
  DEPS ${all_libs} linenav_cli CLI11::CLI11 nlohmann_json::nlohmann_json)
target_include_directories(linenav PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/linenav)

# Other binaries (linenavd, linenavctl) and what the three share (common/: --version, exit
# codes, progress, man page and completion generators) live in their own folders.
linenav_add_subdirectories()
# The daemon and the client share the command-line conventions (linked here so that their
# own folders need no edit).
target_link_libraries(linenavd PRIVATE linenav_cli)
target_link_libraries(linenavctl PRIVATE linenav_cli)
