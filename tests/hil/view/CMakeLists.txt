# SPDX-License-Identifier: MIT
# The live view on the daemon's bench: a repeat of the room (the map the fixture hil.room_map
# teaches) served over HTTP, frames decoded with the overlay checked, and `linenavctl view
# --out` saving them. One ctest entry, about 10 s (most of it the bench's start and the
# repeat's initial localization).
add_executable(view_hil_test view_test.cpp)
target_link_libraries(view_hil_test PRIVATE linenav::pipeline linenav::devices_sim linenav::sim_loop opencv_imgcodecs GTest::gtest
                      GTest::gtest_main)
target_compile_definitions(view_hil_test PRIVATE LINENAVCTL="$<TARGET_FILE:linenavctl>"
                           LINENAV_HIL_ROOM_MAP="${PROJECT_BINARY_DIR}/tests/hil/maps/room")
add_dependencies(view_hil_test linenavctl)
linenav_target_warnings(view_hil_test)
linenav_apply_sanitizers(view_hil_test)
add_test(NAME hil.view COMMAND view_hil_test)
set_tests_properties(hil.view PROPERTIES LABELS hil TIMEOUT 120 RUN_SERIAL TRUE WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                     FIXTURES_REQUIRED hil_room_map)
set_property(GLOBAL APPEND PROPERTY LINENAV_TEST_TARGETS view_hil_test)
