linenav_add_gtest(NAME pipeline_runtime_tests LABELS pipeline
  SOURCES watchdog_test.cpp control_socket_test.cpp teach_session_test.cpp
  DEPS linenav::pipeline)

# The multi-threaded parts of the runtime: the one e-stop latch, the control server against
# hostile clients, the daemon's estop/release/restart paths. Label concurrency: TSan runs
# them (make sanitize-core, in CI).
linenav_add_gtest(NAME pipeline_runtime_concurrency_tests LABELS concurrency
  SOURCES estop_latch_test.cpp control_server_test.cpp daemon_test.cpp
  DEPS linenav::pipeline)
