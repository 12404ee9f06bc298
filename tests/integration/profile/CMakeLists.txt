# SPDX-License-Identifier: MIT
# `linenav profile` end to end: teach the room, build the map, run the threaded repeat
# pipeline on the simulated bench for 5 s and check the JSON report's shape and that
# frames flowed. No timing bound: the machine running the tests is shared.
add_test(NAME integration.profile.room_json
  COMMAND ${CMAKE_COMMAND} -DLINENAV=$<TARGET_FILE:linenav> -DWORK=${CMAKE_CURRENT_BINARY_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_profile_json.cmake)
set_tests_properties(integration.profile.room_json PROPERTIES LABELS integration TIMEOUT 600
                     WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})

# The simulated bench the profile runs on: the wire tap logs what the real driver writes to
# the simulated Pioneer, with times the simulated robot's side confirms.
linenav_add_gtest(NAME profile_sim_bench_tests LABELS integration
  SOURCES sim_bench_test.cpp
  DEPS linenav::sim_bench)
