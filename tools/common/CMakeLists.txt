# SPDX-License-Identifier: MIT
# What the three tools share on the command line (cli.hpp): --version, exit codes, "did you
# mean" for mistyped commands, progress display, and the generators of the man pages and
# bash completions installed below. Not part of the installed libraries.

# The version source is rewritten at every build when the commit changes (and only then).
set(version_source ${CMAKE_CURRENT_BINARY_DIR}/version_info.cpp)
set(LINENAV_GIT_COMMIT "" CACHE STRING "Commit --version reports when the source has no .git (a tarball)")
add_custom_target(linenav_version_info
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${version_source}
          -DVERSION=${PROJECT_VERSION} -DCOMMIT=${LINENAV_GIT_COMMIT} -DBUILD_TYPE=${CMAKE_BUILD_TYPE}
          "-DCOMPILER=${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}"
          -P ${PROJECT_SOURCE_DIR}/cmake/LinenavVersion.cmake
  BYPRODUCTS ${version_source}
  VERBATIM)

add_library(linenav_cli STATIC cli.cpp progress.cpp tool_docs.cpp version.cpp ${version_source})
add_dependencies(linenav_cli linenav_version_info)
target_include_directories(linenav_cli PUBLIC ${LINENAV_INCLUDE_ROOT})
target_compile_features(linenav_cli PUBLIC cxx_std_20)
target_link_libraries(linenav_cli PUBLIC CLI11::CLI11)
linenav_target_warnings(linenav_cli)
linenav_apply_sanitizers(linenav_cli)
