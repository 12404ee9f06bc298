# SPDX-License-Identifier: MIT
linenav_add_library(
  NAME features FOLDER pipeline/features
  SOURCES extractor.cpp line_geometry.cpp fast_lbd.cpp undistort.cpp
  PUBLIC_DEPS linenav::core opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_calib3d opencv_ximgproc opencv_line_descriptor)
# FastLbd's sample loop vectorizes across the rows of a line's support region; GCC's -O2 cost
# model does not vectorize loops that need a remainder, -O3 does (measured in BM_Describe).
set_source_files_properties(fast_lbd.cpp PROPERTIES COMPILE_OPTIONS "$<$<NOT:$<CONFIG:Debug>>:-O3>")
