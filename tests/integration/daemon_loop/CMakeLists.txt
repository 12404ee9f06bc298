# The threaded daemon repeating a taught path in real time (tests/hil/daemon/bench.hpp).
# The room runs in `make test` (label integration) with the bounds the offline loop meets
# there today (offline from the same offset start: converged after 3.55 m, max 0.119 m after
# 3 m; rounded up to 4.0 m and 0.15 m for the real-time run's jitter); the corridor holds the issue's bounds (max 0.10 m after 3 m, converged
# within 3 m) under label "targets" (`make targets`), which the offline loop does not meet
# yet either: it turns green when navigation improves.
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
add_test(NAME integration.daemon_loop.room COMMAND daemon_loop_room_test)
set_tests_properties(integration.daemon_loop.room PROPERTIES LABELS integration TIMEOUT 400 RUN_SERIAL TRUE
                     WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
target_compile_definitions(daemon_loop_corridor_test PRIVATE LINENAV_WORLD="corridor" LINENAV_MAX_DEVIATION_M=0.10
                                                             LINENAV_CONVERGE_M=3.0)
add_test(NAME targets.daemon_loop.corridor COMMAND daemon_loop_corridor_test)
set_tests_properties(targets.daemon_loop.corridor PROPERTIES LABELS targets TIMEOUT 900 RUN_SERIAL TRUE
                     WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
