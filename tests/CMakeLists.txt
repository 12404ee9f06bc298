# SPDX-License-Identifier: MIT
# Test tree: unit/ mirrors the source folders; integration/, hil/, fuzz/, bench/,
# architecture/ (the library dependency check) and support/ (shared helpers). Every folder
# below that has a CMakeLists.txt is added, at any depth, so a new test folder needs no edit
# here. Labels: the library name (core, matching, ...),
# "concurrency" for tests TSan should run, "no-sanitize" for tests too slow under ASan.
find_package(GTest REQUIRED)
if(LINENAV_BUILD_BENCH)
  find_package(benchmark REQUIRED)  # tools/install-deps bench
endif()
include(GoogleTest)

file(GLOB_RECURSE test_lists CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
list(SORT test_lists)
foreach(list_file IN LISTS test_lists)
  get_filename_component(dir ${list_file} DIRECTORY)
  file(RELATIVE_PATH rel ${CMAKE_CURRENT_SOURCE_DIR} ${dir})
  # Skip CMake projects that are built separately (the install consumer).
  if(NOT rel MATCHES "^install/consumer")
    if(NOT rel MATCHES "^bench" OR LINENAV_BUILD_BENCH)
      add_subdirectory(${dir} ${CMAKE_CURRENT_BINARY_DIR}/${rel})
    endif()
  endif()
endforeach()
