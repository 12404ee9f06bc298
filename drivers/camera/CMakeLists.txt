# SPDX-License-Identifier: MIT
# Cameras: every *.cpp in this folder is part of linenav::camera.
file(GLOB camera_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
linenav_add_library(NAME camera FOLDER drivers/camera
  SOURCES ${camera_sources}
  PUBLIC_DEPS linenav::core opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d
  PRIVATE_DEPS PkgConfig::ARAVIS ZLIB::ZLIB)
