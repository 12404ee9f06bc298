# linenavd with a bad config: exit code 2 and one line naming file, line, key and rule.
execute_process(COMMAND ${DAEMON} --config ${CONFIG} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 2)
  message(FATAL_ERROR "expected exit code 2, got ${rc}: ${err}")
endif()
if(NOT err MATCHES "^linenavd: [^\n]*bad-lambda.yaml:2: control.lambda = -0.4: must be > 0\n$")
  message(FATAL_ERROR "unexpected message: '${err}'")
endif()
