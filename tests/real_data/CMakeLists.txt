# SPDX-License-Identifier: MIT
# Tests on real image sequences kept outside the project (../shared/data in CI). They are
# registered only when LINENAV_REAL_DATA names that directory at configure time (absolute,
# or relative to the source root), so a user's `make test` needs nothing outside the
# project. A set variable whose directory lacks the data makes the tests fail, not skip.
if(DEFINED ENV{LINENAV_REAL_DATA} AND NOT "$ENV{LINENAV_REAL_DATA}" STREQUAL "")
  set(real_data "$ENV{LINENAV_REAL_DATA}")
  if(NOT IS_ABSOLUTE "${real_data}")
    set(real_data "${PROJECT_SOURCE_DIR}/${real_data}")
  endif()
  get_filename_component(real_data "${real_data}" ABSOLUTE)
  message(STATUS "linenav: real-data tests read ${real_data}")
  linenav_add_gtest(NAME real_data_tests LABELS real_data TIMEOUT 300
    SOURCES hallway_test.cpp
    DEPS linenav::camera linenav::map)
  target_compile_definitions(real_data_tests PRIVATE LINENAV_REAL_DATA_DIR="${real_data}")
  add_test(NAME RealHallwayThroughTheLinenavTool
    COMMAND ${CMAKE_COMMAND} -DLINENAV=$<TARGET_FILE:linenav> -DDATA=${real_data}/mononav-hallway
            -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_hallway.cmake)
  set_tests_properties(RealHallwayThroughTheLinenavTool PROPERTIES LABELS real_data TIMEOUT 300)
endif()
