# SPDX-License-Identifier: MIT
linenav_add_gtest(NAME devices_tests LABELS devices
  SOURCES devices_test.cpp
  DEPS linenav::devices_sim)
