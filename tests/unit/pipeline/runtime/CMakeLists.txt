# SPDX-License-Identifier: MIT
linenav_add_gtest(NAME pipeline_runtime_tests LABELS pipeline
  SOURCES watchdog_test.cpp control_socket_test.cpp teach_session_test.cpp run_log_test.cpp
  DEPS linenav::pipeline)

# The multi-threaded parts of the runtime: the one e-stop latch, the control server against
# hostile clients, the daemon's estop/release/restart paths. Label concurrency: TSan runs
# them (make sanitize-core, in CI). One ctest entry for the binary: its tests take 8 s
# together, and starting the binary (the whole pipeline and OpenCV) once per test cost more.
add_executable(pipeline_runtime_concurrency_tests estop_latch_test.cpp control_server_test.cpp daemon_test.cpp
               slot_handoff_test.cpp)
target_link_libraries(pipeline_runtime_concurrency_tests PRIVATE linenav::pipeline linenav::devices_sim GTest::gtest
                      GTest::gtest_main)
linenav_target_warnings(pipeline_runtime_concurrency_tests)
linenav_apply_sanitizers(pipeline_runtime_concurrency_tests)
add_test(NAME pipeline.runtime.concurrency COMMAND pipeline_runtime_concurrency_tests)
set_tests_properties(pipeline.runtime.concurrency PROPERTIES LABELS concurrency TIMEOUT 300
                     WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_property(GLOBAL APPEND PROPERTY LINENAV_TEST_TARGETS pipeline_runtime_concurrency_tests)

# The live view (triple buffer, HTTP server, overlay, config): one ctest entry, about 3 s.
add_executable(pipeline_live_view_tests live_view_test.cpp)
target_link_libraries(pipeline_live_view_tests PRIVATE linenav::pipeline opencv_imgcodecs GTest::gtest GTest::gtest_main)
linenav_target_warnings(pipeline_live_view_tests)
linenav_apply_sanitizers(pipeline_live_view_tests)
add_test(NAME pipeline.runtime.live_view COMMAND pipeline_live_view_tests)
set_tests_properties(pipeline.runtime.live_view PROPERTIES LABELS pipeline TIMEOUT 120
                     WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_property(GLOBAL APPEND PROPERTY LINENAV_TEST_TARGETS pipeline_live_view_tests)
