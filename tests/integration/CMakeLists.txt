# Closed-loop teach and repeat in the simulated world, one binary per world. Each binary is
# one ctest entry (label "integration") so its tests share a single teach run and map.
foreach(world corridor room)
  set(target closed_loop_${world}_test)
  add_executable(${target} closed_loop_test.cpp)
  target_link_libraries(${target} PRIVATE linenav::sim_loop GTest::gtest GTest::gtest_main)
  target_compile_definitions(${target} PRIVATE LINENAV_WORLD="${world}")
  linenav_target_warnings(${target})
  linenav_apply_sanitizers(${target})
  add_test(NAME integration.closed_loop.${world} COMMAND ${target})
  set_tests_properties(integration.closed_loop.${world} PROPERTIES LABELS "integration;no-sanitize" TIMEOUT 900
                       WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_property(GLOBAL APPEND PROPERTY LINENAV_TEST_TARGETS ${target})
endforeach()
