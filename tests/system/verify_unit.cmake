# systemd-analyze verify checks that ExecStart exists, so verify a copy of the unit whose
# ExecStart points at the binary just built; any message at all counts as a failure.
file(READ ${UNIT} text)
string(REPLACE "/usr/bin/linenavd" "${DAEMON}" text "${text}")
file(WRITE ${WORK}/linenavd.service "${text}")
execute_process(COMMAND ${ANALYZE} verify ${WORK}/linenavd.service RESULT_VARIABLE rc OUTPUT_VARIABLE out
                ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT "${out}${err}" STREQUAL "")
  message(FATAL_ERROR "systemd-analyze verify failed (${rc}):\n${out}${err}")
endif()
