# SPDX-License-Identifier: MIT
# The obstacle governor in the daemon (issue 20 point 4; obstacle_daemon_test.cpp): one
# repeat of a 6 m corridor in real time with a person stepping in (heard, felt and seen by
# the camera) and standing for a minute, the bumper, garbage and silent sonar. In `make test`
# (label "integration"), RUN_SERIAL as the daemon_loop tests: it runs at 30 fps in real time.
# Measured (4 runs after the end fix, machine load ~9): 142-175 s wall, of it the repeat
# 119-121 s and the teach 24-54 s (18 s on an idle machine: 134-140 s wall there); clearance
# 0.485-0.503 m, waited 60.2 s, resumed 2.49-2.59 s after the person left, localized again
# 0.08-0.18 s after they left (lost with the person at the bumper in 4 of 4, never while they
# stood 0.5 m ahead), blocked 1.00-1.03 s after the sonar fell silent, ended arrived at the
# end (0.00 m short; the view's upper-quartile scale never below 1.083 before the last 0.2 m).
# It was in `make targets` for 1 of 3 runs ending 0.89 m short: the median of viewScale
# aliased with the floor tiles (navigator.cpp, kArrivalQuantile).
add_executable(obstacle_daemon_test obstacle_daemon_test.cpp)
target_link_libraries(obstacle_daemon_test PRIVATE linenav::pipeline linenav::devices_sim linenav::sim_bench linenav::sim_loop GTest::gtest GTest::gtest_main)
linenav_target_warnings(obstacle_daemon_test)
linenav_apply_sanitizers(obstacle_daemon_test)
add_test(NAME integration.obstacle.daemon COMMAND obstacle_daemon_test)
set_tests_properties(integration.obstacle.daemon PROPERTIES LABELS "integration" TIMEOUT 400 RUN_SERIAL TRUE
                     WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_property(GLOBAL APPEND PROPERTY LINENAV_TEST_TARGETS obstacle_daemon_test)
