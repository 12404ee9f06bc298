# SPDX-License-Identifier: MIT
# Hostile and careless clients against the real linenavd on the simulated bench (issue 16).
# Each TEST of security_hil_test is its own ctest entry (label hil), each with its own daemon
# process, so they run in parallel; the three that repeat or preload a map share the room
# map that the fixture test hil.room_map teaches once (fixture hil_room_map), which the
# daemon's fault tests (tests/hil/daemon) load too instead of teaching it again.
add_executable(security_hil_test security_clients_test.cpp security_motion_test.cpp security_support.cpp)
target_link_libraries(security_hil_test PRIVATE linenav::pipeline linenav::sim_loop GTest::gtest GTest::gtest_main)
set(LINENAV_HIL_ROOM_MAP ${PROJECT_BINARY_DIR}/tests/hil/maps/room CACHE INTERNAL "the hil benches' room map")
target_compile_definitions(security_hil_test PRIVATE LINENAVD="$<TARGET_FILE:linenavd>"
                           LINENAVCTL="$<TARGET_FILE:linenavctl>" LINENAV_HIL_ROOM_MAP="${LINENAV_HIL_ROOM_MAP}")
add_dependencies(security_hil_test linenavd linenavctl)
linenav_target_warnings(security_hil_test)
linenav_apply_sanitizers(security_hil_test)
set_property(GLOBAL APPEND PROPERTY LINENAV_TEST_TARGETS security_hil_test)

add_test(NAME hil.room_map COMMAND security_hil_test --gtest_filter=SecurityFixture.TeachTheRoomMap)
set_tests_properties(hil.room_map PROPERTIES LABELS hil TIMEOUT 300 FIXTURES_SETUP hil_room_map
                     WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
foreach(name
    InvalidUtf8GetsAValidJsonErrorNamingTheByteAndTheDaemonLives
    TenMegabytesWithoutNewlineAreRefusedAndTheDaemonMemoryStaysBounded
    AThousandConnectionsNeitherExhaustTheDaemonNorSpinItNorBlockEstop
    RunningOutOfFileDescriptorsDoesNotSpinTheDaemon
    FiftyClientsThatNeverReadDoNotDelayEstop
    ASilentClientIsClosedAfterTheIdleTimeoutAndSilentClientsDoNotKeepEstopOut
    AViewerIsRefusedReleaseButMayStopTheRobot
    TeachAndRepeatPathsAreConfinedToTheConfiguredRoots
    ReleaseAfterAnEstopInRepeatLeavesTheRobotStoppedUntilResume
    AStartWithNavigationMapSetNeverDrives
    KilledDuringARepeatTheDaemonComesBackLatchedAndTheRobotNeverMoves)
  add_test(NAME hil.security.${name} COMMAND security_hil_test --gtest_filter=Security.${name})
  set_tests_properties(hil.security.${name} PROPERTIES LABELS hil TIMEOUT 120 WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endforeach()
# Fifty hostile clients take both cores of a CI machine; beside another heavy test, without the
# SCHED_FIFO the unit grants the robot port's thread (containers refuse it), the simulated
# robot's SIPs then starve past link_timeout, the link is lost (reconnect: never) and no E_STOP
# can reach the robot (seen 3 of 3 with three copies at once, on main as well). Run alone, it
# measures what it is about: the daemon under its own hostile load.
set_tests_properties(hil.security.FiftyClientsThatNeverReadDoNotDelayEstop PROPERTIES RUN_SERIAL TRUE)
set_tests_properties(hil.security.ReleaseAfterAnEstopInRepeatLeavesTheRobotStoppedUntilResume
                     hil.security.AStartWithNavigationMapSetNeverDrives
                     hil.security.KilledDuringARepeatTheDaemonComesBackLatchedAndTheRobotNeverMoves
                     PROPERTIES FIXTURES_REQUIRED hil_room_map)
