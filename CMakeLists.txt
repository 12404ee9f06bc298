# SPDX-License-Identifier: MIT
# linenav: line-segment visual navigation for a Pioneer 3DX (Bista et al. 2016).
# One library per top-level folder (docs/architecture.md), each exported as linenav::<name>,
# plus the umbrella linenav::linenav.
cmake_minimum_required(VERSION 3.25)
project(linenav VERSION 0.1.0 DESCRIPTION "Line-segment IBVS navigation daemon" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(LINENAV_BUILD_TESTS "Build the tests" ON)
option(LINENAV_BUILD_BENCH "Build the Google Benchmark binaries" ON)
# Warnings are errors for developers and CI (CMakePresets.json: dev, ci, ci-release), not for
# users: a new compiler's new warning must not stop someone building a release.
option(LINENAV_WERROR "Treat warnings in linenav's own code as errors" OFF)
set(LINENAV_SANITIZE "" CACHE STRING "Sanitizers: empty, 'address,undefined' or 'thread'")
option(LINENAV_FUZZ "Build libFuzzer targets (needs clang)" OFF)

# A compiler cache only when one is installed: rebuilds of several checkouts on a 2-core
# machine are the slowest part of a change. Nothing depends on it.
find_program(LINENAV_CCACHE ccache)
if(LINENAV_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_C_COMPILER_LAUNCHER ${LINENAV_CCACHE})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${LINENAV_CCACHE})
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(LinenavHelpers)
include(LinenavDependencies)

# Left to right in the data path; a library never depends on one further right.
foreach(folder core control drivers pipeline tools conf systemd packaging)
  if(EXISTS ${PROJECT_SOURCE_DIR}/${folder}/CMakeLists.txt)
    add_subdirectory(${folder})
  endif()
endforeach()

linenav_add_umbrella()
linenav_install_package()
include(LinenavPackaging)

if(LINENAV_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
