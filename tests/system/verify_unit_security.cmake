# SPDX-License-Identifier: MIT
# The unit's exposure as `systemd-analyze security --offline=yes` scores it must be at most
# MAX (issue 16: 2.0); prints the score and every point that still costs exposure.
execute_process(COMMAND ${ANALYZE} security --offline=yes ${UNIT} RESULT_VARIABLE rc OUTPUT_VARIABLE out
                ERROR_VARIABLE err)
string(REGEX MATCH "Overall exposure level for [^:]*: ([0-9]+\\.[0-9]+)" found "${out}")
if(NOT found)
  message(FATAL_ERROR "no exposure level in the output of systemd-analyze security (${rc}):\n${out}${err}")
endif()
set(score ${CMAKE_MATCH_1})
string(REGEX MATCHALL "✗[^\n]*" costs "${out}")
foreach(line IN LISTS costs)
  string(REGEX REPLACE "  +" " " line "${line}")
  message(STATUS "${line}")
endforeach()
message(STATUS "exposure ${score} (at most ${MAX})")
if(score GREATER MAX)
  message(FATAL_ERROR "exposure ${score} > ${MAX}")
endif()
