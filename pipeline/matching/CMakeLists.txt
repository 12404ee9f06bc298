# SPDX-License-Identifier: MIT
linenav_add_library(
  NAME matching FOLDER pipeline/matching
  SOURCES match.cpp trifocal.cpp trifocal_refine.cpp
  PUBLIC_DEPS linenav::features Eigen3::Eigen opencv_core)
# Hamming distances are popcounts; every x86-64 CPU this runs on has the instruction.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  target_compile_options(linenav_matching PRIVATE -mpopcnt)
endif()
