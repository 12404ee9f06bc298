# SPDX-License-Identifier: MIT
# The allowed dependencies between linenav's libraries (docs/architecture.md, "Libraries").
# At configure time every library's and tool's direct link dependencies are written to
# library_edges.txt; the test compares them with allowed_dependencies.txt, so a new edge
# (or a library the table does not know) fails until the table, and with it the design,
# is changed on purpose.
get_property(linenav_libs GLOBAL PROPERTY LINENAV_LIBRARIES)
set(edges "")
foreach(target IN LISTS linenav_libs ITEMS linenav linenavd linenavctl)
  if(NOT TARGET ${target})
    continue()
  endif()
  get_target_property(deps ${target} LINK_LIBRARIES)
  if(NOT deps)
    set(deps "")
  endif()
  set(names "")
  foreach(dep IN LISTS deps)
    # "::@(dir)" items are CMake's markers around links made from another directory.
    if(dep MATCHES "^::@")
      continue()
    endif()
    if(TARGET ${dep})
      get_target_property(aliased ${dep} ALIASED_TARGET)
      if(aliased)
        set(dep ${aliased})
      endif()
    endif()
    string(REGEX REPLACE "^linenav_" "" dep "${dep}")
    list(APPEND names "${dep}")
  endforeach()
  list(REMOVE_DUPLICATES names)
  list(SORT names)
  string(REGEX REPLACE "^linenav_" "" name "${target}")
  list(JOIN names " " joined)
  string(APPEND edges "${name}: ${joined}\n")
endforeach()
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/library_edges.txt "${edges}")

add_test(NAME LibraryDependenciesAreTheAllowedOnes
  COMMAND ${CMAKE_COMMAND} -DEDGES=${CMAKE_CURRENT_BINARY_DIR}/library_edges.txt
          -DALLOWED=${CMAKE_CURRENT_SOURCE_DIR}/allowed_dependencies.txt
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_dependencies.cmake)
set_tests_properties(LibraryDependenciesAreTheAllowedOnes PROPERTIES LABELS architecture)

# The checker itself must fail on what it exists to catch: a new edge, and a production
# library reaching the simulator through another library.
function(linenav_dependency_check_refuses name edges allowed message)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/${name}_edges.txt "${edges}")
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/${name}_allowed.txt "${allowed}")
  add_test(NAME LibraryDependencyCheckRefuses${name}
    COMMAND ${CMAKE_COMMAND} -DEDGES=${CMAKE_CURRENT_BINARY_DIR}/${name}_edges.txt
            -DALLOWED=${CMAKE_CURRENT_BINARY_DIR}/${name}_allowed.txt
            -P ${CMAKE_CURRENT_SOURCE_DIR}/check_dependencies.cmake)
  set_tests_properties(LibraryDependencyCheckRefuses${name} PROPERTIES LABELS architecture
    PASS_REGULAR_EXPRESSION "${message}")
endfunction()
linenav_dependency_check_refuses(ANewEdge "core: yaml-cpp opencv_core\n" "core: yaml-cpp\nproduction: core\n"
  "core -> opencv_core: not an allowed dependency")
linenav_dependency_check_refuses(TheSimulatorInProduction "core:\nsim: core\nmid: sim\ntop: mid\n"
  "core:\nsim: core\nmid: sim\ntop: mid\nproduction: core top\n" "top reaches sim \\(top -> mid -> sim\\)")

linenav_add_gtest(NAME architecture_tests LABELS architecture
  SOURCES defaults_test.cpp
  DEPS linenav::map linenav::control)

# Every source, build and script file names its licence (SPDX line in its first three lines);
# the checker lists each file that does not.
add_test(NAME EverySourceFileNamesItsLicence
  COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_spdx.cmake)
set_tests_properties(EverySourceFileNamesItsLicence PROPERTIES LABELS architecture)
# ... and the checker fails on a file without one.
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/spdx_refuses/core/unlicensed.cpp "// A file without its licence line.\n")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/spdx_refuses/CMakeLists.txt "# SPDX-License-Identifier: MIT\n")
add_test(NAME LicenceCheckRefusesAFileWithoutSpdx
  COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_BINARY_DIR}/spdx_refuses -P ${CMAKE_CURRENT_SOURCE_DIR}/check_spdx.cmake)
set_tests_properties(LicenceCheckRefusesAFileWithoutSpdx PROPERTIES LABELS architecture
  PASS_REGULAR_EXPRESSION "1 of 2 files have no SPDX.*core/unlicensed\\.cpp")

# No C++ source file is longer than 600 lines (issue 18); the checker names each longer one.
# Two files are still over and held at today's length until they are split (issue 18 open):
# the trifocal estimation (tensor, linear fit and RANSAC; its LM refinement is in
# trifocal_refine.cpp) and the simulated Pioneer (ARCOS server, motion and sensors).
set(length_ceilings "pipeline/matching/trifocal.cpp=671;drivers/sim/pioneer/sim_pioneer.cpp=668")
add_test(NAME NoSourceFileIsLongerThan600Lines
  COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -DMAX_LINES=600 "-DCEILINGS=${length_ceilings}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_file_length.cmake)
set_tests_properties(NoSourceFileIsLongerThan600Lines PROPERTIES LABELS architecture)
# ... and the checker fails on a file one line over the limit, not on one at the limit.
string(REPEAT "int x;\n" 601 over)
string(REPEAT "int x;\n" 600 at)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/length_refuses/core/long.cpp "${over}")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/length_refuses/core/at_limit.hpp "${at}")
add_test(NAME LengthCheckRefusesAFileOver600Lines
  COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_BINARY_DIR}/length_refuses -DMAX_LINES=600
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_file_length.cmake)
set_tests_properties(LengthCheckRefusesAFileOver600Lines PROPERTIES LABELS architecture
  PASS_REGULAR_EXPRESSION "1 of 2 C\\+\\+ files are longer than 600 lines.*601 core/long\\.cpp")
# ... and a file with a ceiling fails once it grows past it.
add_test(NAME LengthCheckRefusesAFileOverItsCeiling
  COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_BINARY_DIR}/length_refuses -DMAX_LINES=600
          "-DCEILINGS=core/long.cpp=600" -P ${CMAKE_CURRENT_SOURCE_DIR}/check_file_length.cmake)
set_tests_properties(LengthCheckRefusesAFileOverItsCeiling PROPERTIES LABELS architecture
  PASS_REGULAR_EXPRESSION "core/long\\.cpp \\(601 lines\\): over its ceiling of 600")
