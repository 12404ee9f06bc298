# SPDX-License-Identifier: MIT
# linenav_add_hil_bench(NAME <n> SOURCES ... [DEPS ...] [TIMEOUT s]): a gtest binary
# <n>_hil_test that drives the daemon's bench through linenavctl and repeats the room map the
# fixture hil.room_map teaches (tests/hil/security); one ctest entry hil.<n> (label hil),
# run alone (it times the robot's answers).
include_guard(GLOBAL)
function(linenav_add_hil_bench)
  cmake_parse_arguments(ARG "" "NAME;TIMEOUT" "SOURCES;DEPS" ${ARGN})
  set(target ${ARG_NAME}_hil_test)
  add_executable(${target} ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE linenav::pipeline linenav::devices_sim linenav::sim_loop ${ARG_DEPS}
                        GTest::gtest GTest::gtest_main)
  target_compile_definitions(${target} PRIVATE LINENAVCTL="$<TARGET_FILE:linenavctl>"
                             LINENAV_HIL_ROOM_MAP="${PROJECT_BINARY_DIR}/tests/hil/maps/room")
  add_dependencies(${target} linenavctl)
  linenav_target_warnings(${target})
  linenav_apply_sanitizers(${target})
  add_test(NAME hil.${ARG_NAME} COMMAND ${target})
  set_tests_properties(hil.${ARG_NAME} PROPERTIES LABELS hil TIMEOUT ${ARG_TIMEOUT} RUN_SERIAL TRUE
                       WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} FIXTURES_REQUIRED hil_room_map)
  set_property(GLOBAL APPEND PROPERTY LINENAV_TEST_TARGETS ${target})
endfunction()
