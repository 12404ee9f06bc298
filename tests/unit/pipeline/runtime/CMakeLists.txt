linenav_add_gtest(NAME pipeline_runtime_tests LABELS pipeline
  SOURCES watchdog_test.cpp control_socket_test.cpp teach_session_test.cpp run_log_test.cpp
  DEPS linenav::pipeline)
