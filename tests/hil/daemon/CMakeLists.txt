# SPDX-License-Identifier: MIT
# The daemon on the bench: fault injection (each fault to zero velocity or E_STOP within
# one deadline + 20 ms, measured on the simulated robot's side), the persistent e-stop
# latch and teach mode through linenavctl. One binary, one ctest entry (label hil); the map of
# the room it repeats is the one the fixture hil.room_map teaches (tests/hil/security).
add_executable(daemon_hil_test daemon_faults_test.cpp)
target_link_libraries(daemon_hil_test PRIVATE linenav::pipeline linenav::devices_sim linenav::sim_loop GTest::gtest
                      GTest::gtest_main)
target_compile_definitions(daemon_hil_test PRIVATE LINENAVCTL="$<TARGET_FILE:linenavctl>"
                           LINENAV_HIL_ROOM_MAP="${PROJECT_BINARY_DIR}/tests/hil/maps/room")
add_dependencies(daemon_hil_test linenavctl)
linenav_target_warnings(daemon_hil_test)
linenav_apply_sanitizers(daemon_hil_test)
add_test(NAME hil.daemon COMMAND daemon_hil_test)
set_tests_properties(hil.daemon PROPERTIES LABELS hil TIMEOUT 300 RUN_SERIAL TRUE WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                     FIXTURES_REQUIRED hil_room_map)
set_property(GLOBAL APPEND PROPERTY LINENAV_TEST_TARGETS daemon_hil_test)
