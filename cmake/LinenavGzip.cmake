# SPDX-License-Identifier: MIT
# cmake -P script: OUT = gzip -9n IN (no file name or time stamp inside: reproducible).
execute_process(COMMAND ${GZIP} -9 -n -c ${IN} OUTPUT_FILE ${OUT} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  file(REMOVE ${OUT})
  message(FATAL_ERROR "gzip ${IN} failed (${rc})")
endif()
