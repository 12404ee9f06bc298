# SPDX-License-Identifier: MIT
# systemd-analyze verify checks that ExecStart exists, so verify a copy of the unit whose
# ExecStart points at the binary just built (the unit in the source tree names /usr/bin, the
# installed one the install prefix); any message at all counts as a failure.
file(READ ${UNIT} text)
string(REGEX REPLACE "ExecStart=[^ \n]*/linenavd" "ExecStart=${DAEMON}" text "${text}")
get_filename_component(name ${UNIT} NAME)
file(WRITE ${WORK}/${name} "${text}")
execute_process(COMMAND ${ANALYZE} verify ${WORK}/${name} RESULT_VARIABLE rc OUTPUT_VARIABLE out
                ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT "${out}${err}" STREQUAL "")
  message(FATAL_ERROR "systemd-analyze verify failed (${rc}):\n${out}${err}")
endif()
