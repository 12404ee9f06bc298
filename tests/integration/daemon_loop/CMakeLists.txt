# SPDX-License-Identifier: MIT
# The threaded daemon repeating a taught path in real time (tests/hil/daemon/bench.hpp).
# LINENAV_TRACE=PREFIX writes PREFIX_repeat.csv, the navigator's diagnostics frame by frame
# in the columns of `linenav demo --trace` plus the pipeline's latencies.
# The room runs in `make test` (label "integration"); the corridor, 290 s of real time, is a
# long run (label "long": `make long`), out of `make test` since the suite reached 1142 s of
# its 20 minutes on 2 cores. Both run one at a time (RUN_SERIAL: they run in real time at
# 30 fps and share the 2 cores with nothing else):
# - the corridor holds the issue's bounds (converged within 3 m, max 0.10 m after 3 m).
#   Measured on main: converge 2.44 m, after 3 m mean 0.011 / rms 0.016 / max 0.059 m,
#   7749 frames, 1 deadline miss, e2e p99 23.7 ms; about 290 s wall, 140 s CPU.
# - the room holds looser bounds (4.0 m, 0.15 m) than the offline loop (3 m, 0.05 m): in
#   real time it measured converge 2.33 m, max 0.082 m (offline at 20 fps: 2.25 m,
#   0.027 m). The gap is not understood yet; the room run guards the loop against
#   regressions (before the degenerate-J_a hold it latched localization_lost at 5.9 m)
#   rather than the room's accuracy. About 140 s wall, 65 s CPU.
# LINENAV_TRACE=PREFIX on either binary gives the per-frame trace to compare with
# `linenav demo --world W --fps 30 --trace`.
foreach(world room corridor)
  set(target daemon_loop_${world}_test)
  add_executable(${target} daemon_loop_test.cpp)
  target_link_libraries(${target} PRIVATE linenav::pipeline linenav::devices_sim linenav::sim_loop GTest::gtest
                        GTest::gtest_main)
  # The run directory the repeat leaves is drawn with `linenav run show`.
  target_compile_definitions(${target} PRIVATE LINENAV_TOOL="$<TARGET_FILE:linenav>")
  add_dependencies(${target} linenav)
  linenav_target_warnings(${target})
  linenav_apply_sanitizers(${target})
  set_property(GLOBAL APPEND PROPERTY LINENAV_TEST_TARGETS ${target})
endforeach()
target_compile_definitions(daemon_loop_room_test PRIVATE LINENAV_WORLD="room" LINENAV_MAX_DEVIATION_M=0.15
                                                         LINENAV_CONVERGE_M=4.0)
add_test(NAME integration.daemon_loop.room COMMAND daemon_loop_room_test)
set_tests_properties(integration.daemon_loop.room PROPERTIES LABELS integration TIMEOUT 400 RUN_SERIAL TRUE
                     WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
target_compile_definitions(daemon_loop_corridor_test PRIVATE LINENAV_WORLD="corridor" LINENAV_MAX_DEVIATION_M=0.10
                                                             LINENAV_CONVERGE_M=3.0)
add_test(NAME integration.daemon_loop.corridor COMMAND daemon_loop_corridor_test)
set_tests_properties(integration.daemon_loop.corridor PROPERTIES LABELS "integration;long" TIMEOUT 900 RUN_SERIAL TRUE
                     WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
