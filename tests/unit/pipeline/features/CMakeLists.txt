# SPDX-License-Identifier: MIT
linenav_add_gtest(NAME features_tests LABELS features
  SOURCES features_test.cpp
  DEPS linenav::features opencv_imgproc)
