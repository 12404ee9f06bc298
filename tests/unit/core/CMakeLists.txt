# SPDX-License-Identifier: MIT
linenav_add_gtest(NAME core_tests LABELS core
  SOURCES spsc_ring_test.cpp frame_pool_test.cpp config_test.cpp profile_test.cpp thread_test.cpp clock_test.cpp
          latency_histogram_test.cpp yaml_scan_test.cpp durable_file_test.cpp intrinsics_yaml_test.cpp
          enum_names_test.cpp
  DEPS linenav::core)
# Multi-threaded tests: also run under TSan by `make sanitize` / `make sanitize-core`.
linenav_add_gtest(NAME core_concurrency_tests LABELS concurrency TIMEOUT 300
  SOURCES spsc_ring_stress_test.cpp frame_pool_stress_test.cpp seqlock_words_test.cpp
  DEPS linenav::core)
