# SPDX-License-Identifier: MIT
# Helpers that give every linenav library, test and benchmark the same shape.
#
# Headers live next to their sources and are included as "linenav/<folder>/<file>.hpp".
# In the build tree that prefix is a symlink to the source root; installed, the headers
# are copied to include/linenav/<folder>/.

set(LINENAV_INCLUDE_ROOT ${PROJECT_BINARY_DIR}/include)
file(MAKE_DIRECTORY ${LINENAV_INCLUDE_ROOT})
if(NOT EXISTS ${LINENAV_INCLUDE_ROOT}/linenav)
  file(CREATE_LINK ${PROJECT_SOURCE_DIR} ${LINENAV_INCLUDE_ROOT}/linenav SYMBOLIC)
endif()

set_property(GLOBAL PROPERTY LINENAV_LIBRARIES "")

# Warnings for our own code only; third-party headers are included as SYSTEM by their
# imported targets.
function(linenav_target_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                           -Woverloaded-virtual)
  if(LINENAV_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

function(linenav_apply_sanitizers target)
  if(LINENAV_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=${LINENAV_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
    target_link_options(${target} PRIVATE -fsanitize=${LINENAV_SANITIZE})
  endif()
endfunction()

# linenav_add_library(NAME <name> FOLDER <dir relative to source root>
#                     SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# Creates target linenav_<name> with alias linenav::<name>, installs its headers under
# include/linenav/<FOLDER>/ and adds it to the exported package.
function(linenav_add_library)
  cmake_parse_arguments(ARG "" "NAME;FOLDER" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  set(target linenav_${ARG_NAME})
  add_library(${target} ${ARG_SOURCES})
  add_library(linenav::${ARG_NAME} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${ARG_NAME} OUTPUT_NAME linenav_${ARG_NAME})
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${LINENAV_INCLUDE_ROOT}>
                                              $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_features(${target} PUBLIC cxx_std_20)
  target_link_libraries(${target} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  linenav_target_warnings(${target})
  linenav_apply_sanitizers(${target})
  file(GLOB headers CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/${ARG_FOLDER}/*.hpp)
  install(FILES ${headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/linenav/${ARG_FOLDER})
  install(TARGETS ${target} EXPORT linenavTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  set_property(GLOBAL APPEND PROPERTY LINENAV_LIBRARIES ${target})
endfunction()

# linenav_add_executable(NAME <name> SOURCES ... DEPS ... [INSTALL])
function(linenav_add_executable)
  cmake_parse_arguments(ARG "INSTALL" "NAME" "SOURCES;DEPS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_DEPS})
  linenav_target_warnings(${ARG_NAME})
  linenav_apply_sanitizers(${ARG_NAME})
  if(ARG_INSTALL)
    install(TARGETS ${ARG_NAME} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endfunction()

# Adds every immediate subdirectory of the current source dir that has a CMakeLists.txt,
# so a new library or test folder plugs in without editing a shared list.
function(linenav_add_subdirectories)
  file(GLOB children LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
  list(SORT children)
  foreach(child IN LISTS children)
    if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${child} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${child}/CMakeLists.txt)
      add_subdirectory(${child})
    endif()
  endforeach()
endfunction()

function(linenav_add_umbrella)
  get_property(libs GLOBAL PROPERTY LINENAV_LIBRARIES)
  add_library(linenav_linenav INTERFACE)
  add_library(linenav::linenav ALIAS linenav_linenav)
  set_target_properties(linenav_linenav PROPERTIES EXPORT_NAME linenav)
  target_link_libraries(linenav_linenav INTERFACE ${libs})
  install(TARGETS linenav_linenav EXPORT linenavTargets)
endfunction()

function(linenav_install_package)
  set(cmakedir ${CMAKE_INSTALL_LIBDIR}/cmake/linenav)
  install(EXPORT linenavTargets NAMESPACE linenav:: DESTINATION ${cmakedir})
  configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/linenavConfig.cmake.in
                                ${PROJECT_BINARY_DIR}/linenavConfig.cmake
                                INSTALL_DESTINATION ${cmakedir})
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/linenavConfigVersion.cmake
                                   COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/linenavConfig.cmake ${PROJECT_BINARY_DIR}/linenavConfigVersion.cmake
          DESTINATION ${cmakedir})
endfunction()

# linenav_add_gtest(NAME <name> SOURCES ... DEPS ... [LABELS ...] [TIMEOUT s])
# One GoogleTest binary; each TEST becomes its own ctest entry. LABELS takes one label
# (gtest_discover_tests cannot pass a list through): the library, or "concurrency" for
# multi-threaded tests that TSan must see (ctest -L takes a regex to select several).
function(linenav_add_gtest)
  cmake_parse_arguments(ARG "" "NAME;TIMEOUT;LABELS" "SOURCES;DEPS" ${ARGN})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  list(LENGTH ARG_LABELS label_count)
  if(label_count GREATER 1)
    message(FATAL_ERROR "linenav_add_gtest(${ARG_NAME}): give one label, not '${ARG_LABELS}'")
  endif()
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gmock GTest::gtest_main)
  linenav_target_warnings(${ARG_NAME})
  linenav_apply_sanitizers(${ARG_NAME})
  gtest_discover_tests(${ARG_NAME} DISCOVERY_TIMEOUT 60
                       PROPERTIES LABELS ${ARG_LABELS} TIMEOUT ${ARG_TIMEOUT}
                       WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_property(GLOBAL APPEND PROPERTY LINENAV_TEST_TARGETS ${ARG_NAME})
endfunction()

# linenav_add_benchmark(NAME <name> SOURCES ... DEPS ...): a Google Benchmark binary that
# `make bench` runs, writing build/bench/<name>.json.
function(linenav_add_benchmark)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;DEPS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_DEPS} benchmark::benchmark)
  linenav_target_warnings(${ARG_NAME})
  set_target_properties(${ARG_NAME} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench/bin)
  set_property(GLOBAL APPEND PROPERTY LINENAV_BENCH_TARGETS ${ARG_NAME})
endfunction()
