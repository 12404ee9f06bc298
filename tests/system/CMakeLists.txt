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
