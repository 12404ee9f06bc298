# SPDX-License-Identifier: MIT
# Camera driver tests. Each family of tests describes its binaries in its own *.cmake file
# here, so drivers added in parallel do not edit one shared list.
file(GLOB camera_test_parts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
list(SORT camera_test_parts)
foreach(part IN LISTS camera_test_parts)
  include(${part})
endforeach()
