# SPDX-License-Identifier: MIT
# linenavd with a bad config: exit code 2 and one line on stderr naming file, line, key and
# rule. -DDAEMON=linenavd -DCONFIG=file [-DCHECK=ON: run --check] [-DEXPECT=regex of the
# message after "linenavd: FILE"; default the bad-lambda case].
set(args --config ${CONFIG})
if(CHECK)
  list(PREPEND args --check)
endif()
if(NOT DEFINED EXPECT)
  set(EXPECT ":2: control.lambda = -0.4: must be in \\(0, 100\\]")
endif()
execute_process(COMMAND ${DAEMON} ${args} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 2)
  message(FATAL_ERROR "expected exit code 2, got ${rc}: ${out}${err}")
endif()
string(REGEX REPLACE "([][+.*()^$?|\\\\])" "\\\\\\1" config_re "${CONFIG}")
if(NOT err MATCHES "^linenavd: ${config_re}${EXPECT}\n$")
  message(FATAL_ERROR "unexpected message: '${err}' (expected 'linenavd: ${CONFIG}' + '${EXPECT}')")
endif()
