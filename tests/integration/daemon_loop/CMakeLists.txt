# The threaded daemon repeating a taught path in real time (tests/hil/daemon/bench.hpp).
# LINENAV_TRACE=PREFIX writes PREFIX_repeat.csv, the navigator's diagnostics frame by frame
# in the columns of `linenav demo --trace` plus the pipeline's latencies.
# Both worlds run under label "targets" (`make targets`, not `make test`):
# - the corridor holds the issue's bounds (max 0.10 m after 3 m, converged within 3 m). It
#   completes the map and matches the offline loop at 30 fps (converge 11.7 m, max 0.23 m,
#   rms 0.11 m, both); neither meets the bounds yet.
# - the room holds the bounds of the offline loop (4.0 m, 0.15 m). At 5.9 m along its path
#   the switch to key image 21 leaves a degenerate J_a (3 lines shared with I_NN); the
#   navigator's hold of the last usable omega does not reach the robot (control::
#   SpeedProfile zeroes omega while a ramp stop is pending), so the robot stops in front of
#   the same view and lost -> re-localized onto the same key images -> degenerate repeats
#   until the watchdog latches localization_lost (pipeline.lost_latch_s). The offline loop
#   stops 3 cm earlier there, where re-localization returns the previous key images, and
#   gets through. With omega passed through a ramp stop (tried, not committed: control/ is
#   navigation's) the real-time run completed 4 of 6 times (max 0.136-0.142 m); in the
#   other two no frame after the switch had a usable law, the held omega was 0.018 rad/s
#   and the same loop followed. It comes into make test once navigation handles that spot.
foreach(world room corridor)
  set(target daemon_loop_${world}_test)
  add_executable(${target} daemon_loop_test.cpp)
  target_link_libraries(${target} PRIVATE linenav::pipeline linenav::sim_loop GTest::gtest GTest::gtest_main)
  linenav_target_warnings(${target})
  linenav_apply_sanitizers(${target})
  set_property(GLOBAL APPEND PROPERTY LINENAV_TEST_TARGETS ${target})
endforeach()
target_compile_definitions(daemon_loop_room_test PRIVATE LINENAV_WORLD="room" LINENAV_MAX_DEVIATION_M=0.15
                                                         LINENAV_CONVERGE_M=4.0)
add_test(NAME targets.daemon_loop.room COMMAND daemon_loop_room_test)
set_tests_properties(targets.daemon_loop.room PROPERTIES LABELS targets TIMEOUT 400 RUN_SERIAL TRUE
                     WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
target_compile_definitions(daemon_loop_corridor_test PRIVATE LINENAV_WORLD="corridor" LINENAV_MAX_DEVIATION_M=0.10
                                                             LINENAV_CONVERGE_M=3.0)
add_test(NAME targets.daemon_loop.corridor COMMAND daemon_loop_corridor_test)
set_tests_properties(targets.daemon_loop.corridor PROPERTIES LABELS targets TIMEOUT 900 RUN_SERIAL TRUE
                     WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
