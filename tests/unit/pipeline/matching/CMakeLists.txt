# SPDX-License-Identifier: MIT
linenav_add_gtest(NAME matching_tests LABELS matching
  SOURCES trifocal_test.cpp trifocal_ground_truth_test.cpp match_test.cpp visp_smoke_test.cpp ambiguity_test.cpp
  DEPS linenav::matching)
