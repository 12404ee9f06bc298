linenav_add_library(
  NAME features FOLDER pipeline/features
  SOURCES extractor.cpp line_geometry.cpp fast_lbd.cpp undistort.cpp
  PUBLIC_DEPS linenav::core opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_calib3d opencv_ximgproc opencv_line_descriptor)
