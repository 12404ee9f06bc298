# SPDX-License-Identifier: MIT
# Bench tests: the real ArcosRobot driver against the simulated Pioneer over a pty (and
# TCP on loopback). Timing-based, so they run serially per binary and take seconds.
# One label: linenav_add_gtest cannot pass a label list yet (gtest_discover_tests splits it).
linenav_add_gtest(NAME pioneer_bench_tests LABELS pioneer TIMEOUT 60
  SOURCES bench_test.cpp sonar_bench_test.cpp
  DEPS linenav::pioneer linenav::sim_pioneer linenav::devices_sim)

# The driver's lock-free motion word and e-stop latch under racing threads (TSan in CI).
linenav_add_gtest(NAME pioneer_motion_tests LABELS concurrency TIMEOUT 60
  SOURCES motion_word_test.cpp
  DEPS linenav::pioneer)

# The bring-up commands end to end: `linenav robot info/drive` against `linenav sim robot`.
add_test(NAME pioneer_cli_robot_info_against_sim
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_robot_test.sh $<TARGET_FILE:linenav>
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(pioneer_cli_robot_info_against_sim PROPERTIES LABELS "hil;pioneer" TIMEOUT 60)
