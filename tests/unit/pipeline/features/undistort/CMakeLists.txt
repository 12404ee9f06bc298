# SPDX-License-Identifier: MIT
# Undistortion in the extraction path (pipeline/features/undistort.hpp), and that a map
# built from distorted intrinsics keeps its geometry through save and load.
linenav_add_gtest(NAME features_undistort_tests LABELS features
  SOURCES undistort_test.cpp
  DEPS linenav::features linenav::map opencv_imgproc opencv_calib3d)
