# SPDX-License-Identifier: MIT
# Whole-binary checks of the daemon: the systemd unit verifies, a broken config is refused
# with the key named, and a valid one passes --check.
find_program(SYSTEMD_ANALYZE systemd-analyze REQUIRED)
add_test(NAME SystemdUnitVerifies
  COMMAND ${CMAKE_COMMAND} -DUNIT=${PROJECT_SOURCE_DIR}/systemd/linenavd.service
          -DDAEMON=$<TARGET_FILE:linenavd> -DANALYZE=${SYSTEMD_ANALYZE} -DWORK=${CMAKE_CURRENT_BINARY_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/verify_unit.cmake)
set_tests_properties(SystemdUnitVerifies PROPERTIES LABELS system)
# The unit as `cmake --install` puts it (ExecStart under the install prefix), its exposure
# score, and real-time scheduling, pinning and mlockall under its user, limits and
# capabilities (emulated: no systemd as PID 1 here; see verify_unit_rt.sh).
add_test(NAME SystemdInstalledUnitVerifies
  COMMAND ${CMAKE_COMMAND} -DUNIT=${LINENAV_CONFIGURED_UNIT} -DDAEMON=$<TARGET_FILE:linenavd> -DANALYZE=${SYSTEMD_ANALYZE}
          -DWORK=${CMAKE_CURRENT_BINARY_DIR}/installed -P ${CMAKE_CURRENT_SOURCE_DIR}/verify_unit.cmake)
set_tests_properties(SystemdInstalledUnitVerifies PROPERTIES LABELS system)
add_test(NAME SystemdUnitExposureAtMost2
  COMMAND ${CMAKE_COMMAND} -DUNIT=${PROJECT_SOURCE_DIR}/systemd/linenavd.service -DANALYZE=${SYSTEMD_ANALYZE} -DMAX=2.0
          -P ${CMAKE_CURRENT_SOURCE_DIR}/verify_unit_security.cmake)
set_tests_properties(SystemdUnitExposureAtMost2 PROPERTIES LABELS system)
add_test(NAME SystemdUnitKeepsRealtimeSchedulingAndPinning
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/verify_unit_rt.sh ${PROJECT_SOURCE_DIR}/systemd/linenavd.service
          $<TARGET_FILE:linenavd> $<TARGET_FILE:linenavctl> ${PROJECT_BINARY_DIR}/tests/hil/maps/room)
set_tests_properties(SystemdUnitKeepsRealtimeSchedulingAndPinning PROPERTIES LABELS system TIMEOUT 90
                     SKIP_RETURN_CODE 77 FIXTURES_REQUIRED hil_room_map)

file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/bad-lambda.yaml "control:\n  lambda: -0.4\n")
add_test(NAME LinenavdRefusesBadConfigNamingTheKey
  COMMAND $<TARGET_FILE:linenavd> --config ${CMAKE_CURRENT_BINARY_DIR}/bad-lambda.yaml)
set_tests_properties(LinenavdRefusesBadConfigNamingTheKey PROPERTIES LABELS system WILL_FAIL TRUE)
add_test(NAME LinenavdBadConfigMessage
  COMMAND ${CMAKE_COMMAND} -DDAEMON=$<TARGET_FILE:linenavd> -DCONFIG=${CMAKE_CURRENT_BINARY_DIR}/bad-lambda.yaml
          -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_config_error.cmake)
set_tests_properties(LinenavdBadConfigMessage PROPERTIES LABELS system)
# One config per hole `linenavd --check` once called valid (issue 18): each is refused with
# exit code 2 and a message naming the file, the line and the key.
function(linenav_config_hole name yaml expect)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/hole-${name}.yaml "${yaml}")
  add_test(NAME LinenavdCheckRefuses_${name}
    COMMAND ${CMAKE_COMMAND} -DDAEMON=$<TARGET_FILE:linenavd> -DCONFIG=${CMAKE_CURRENT_BINARY_DIR}/hole-${name}.yaml
            -DCHECK=ON "-DEXPECT=${expect}" -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_config_error.cmake)
  set_tests_properties(LinenavdCheckRefuses_${name} PROPERTIES LABELS system)
endfunction()
linenav_config_hole(InfiniteTimeout "pipeline:\n  stall_s: .inf\n" ":2: pipeline.stall_s = .inf: expected a finite number")
linenav_config_hole(BillionSecondTimeout "robot:\n  link_timeout_s: 1e9\n"
                    ":2: robot.link_timeout_s = 1e9: must be in \\(0, 2\\]")
linenav_config_hole(MissingCpu "pipeline:\n  threads:\n    match: {cpu: 999}\n"
                    ":3: pipeline.threads.match.cpu = 999: must be in \\[0, [0-9]+\\] \\(this machine has [0-9]+ CPUs\\)")
linenav_config_hole(DuplicateKey "control:\n  lambda: 1.5\n  lambda: 0.4\n"
                    ":3: control.lambda: duplicate key \\(first given at line 2\\)")
linenav_config_hole(UnclosedQuote "camera:\n  uri: \"sim:room\nrobot:\n  port: /dev/ttyUSB0\n"
                    ":2: camera.uri: the double quote opening this value is not closed on its line")
linenav_config_hole(UnknownCameraScheme "camera:\n  uri: \"foo:bar\"\n"
                    ":2: camera.uri = foo:bar: unknown camera scheme 'foo' \\(known: [^)]*sim:WORLD[^)]*\\)")
linenav_config_hole(MissingSerialPort "robot:\n  port: /dev/ttyNOPE\n"
                    ":2: robot.port = /dev/ttyNOPE: no such device on this machine")
linenav_config_hole(LinkTimeoutBelowCommandPeriod "robot:\n  command_period_s: 0.2\n  link_timeout_s: 0.1\n"
                    ":3: robot.link_timeout_s: 0.1 s must be longer than robot.command_period_s \\(0.2 s\\)")

add_test(NAME LinenavdAcceptsShippedConfigs
  COMMAND ${CMAKE_COMMAND} -E env $<TARGET_FILE:linenavd> --check --config ${PROJECT_SOURCE_DIR}/conf/linenavd-sim.yaml)
set_tests_properties(LinenavdAcceptsShippedConfigs PROPERTIES LABELS system PASS_REGULAR_EXPRESSION "is valid")

# A crash while teaching (SIGKILL of linenavd mid-recording): the recording is refused as
# incomplete, `linenav record recover` keeps every frame written, and it reads back.
add_test(NAME LinenavdTeachRecordingSurvivesACrash
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/teach_crash_test.sh $<TARGET_FILE:linenavd> $<TARGET_FILE:linenavctl>
          $<TARGET_FILE:linenav>
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(LinenavdTeachRecordingSurvivesACrash PROPERTIES LABELS system TIMEOUT 60)
