# Closed-loop teach and repeat in the simulated world, one binary per world. Each binary is
# one ctest entry (label "integration") so its tests share a single teach run and map.
foreach(world corridor room)
  set(target closed_loop_${world}_test)
  add_executable(${target} closed_loop_test.cpp)
  target_link_libraries(${target} PRIVATE linenav::sim_loop GTest::gtest GTest::gtest_main)
  # Both binaries carry the five perturbed repeats (people, +-30% lighting, blur, furniture
  # moved); see below for which of them run in `make test`.
  target_compile_definitions(${target} PRIVATE LINENAV_WORLD="${world}" LINENAV_PERTURBED=1)
  linenav_target_warnings(${target})
  linenav_apply_sanitizers(${target})
  # What holds today runs in `make test` (and CI): the taught map and initial localization in
  # both worlds, and the repeat from the offset start (completion without touching,
  # convergence within 3 m, the maximum deviation after it) - one repeat per binary, shared
  # by the two offset tests. Measured CPU time of such a binary: corridor ~105 s (teach 31 s,
  # repeat ~70 s), room ~40 s, so with -j2 the label stays under 3 minutes.
  set(filter "ClosedLoop.TaughtMap*:ClosedLoop.InitialLocalization*:ClosedLoop.RepeatFromOffsetStart*")
  add_test(NAME integration.closed_loop.${world} COMMAND ${target} --gtest_filter=${filter})
  set_tests_properties(integration.closed_loop.${world} PROPERTIES LABELS integration TIMEOUT 900
                       WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  # The room's five perturbed repeats (~25 s CPU each) run in make test too, as their own
  # entry. Of the corridor's (~85 s CPU each, plus a 28 s teach per ctest entry) only motion
  # blur does, the one that came closest to failing (lost for good at the second leg until
  # the key image criterion went to 30, navigation.min_three_view_matches); all five would
  # add some 8 minutes of CPU to a suite that must stay near 12 minutes on 2 cores, so the
  # other four run with `make targets` (the whole binary below).
  if(world STREQUAL "room")
    add_test(NAME integration.closed_loop.room.perturbed COMMAND ${target}
             --gtest_filter=ClosedLoop.PerturbedRepeat*)
    set_tests_properties(integration.closed_loop.room.perturbed PROPERTIES LABELS integration TIMEOUT 900
                         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  else()
    add_test(NAME integration.closed_loop.corridor.blur COMMAND ${target}
             --gtest_filter=ClosedLoop.PerturbedRepeatCompletesWithMotionBlur)
    set_tests_properties(integration.closed_loop.corridor.blur PROPERTIES LABELS integration TIMEOUT 900
                         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  endif()
  # The whole binary holds the issue's bounds, the perturbed repeats included. It runs with
  # `make targets`, never silently: label "targets" is only excluded from `make test`. The
  # corridor's (teach, offset repeat, five perturbed repeats) needs ~9 minutes of CPU.
  add_test(NAME targets.closed_loop.${world} COMMAND ${target})
  set_tests_properties(targets.closed_loop.${world} PROPERTIES LABELS targets TIMEOUT 2400
                       WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_property(GLOBAL APPEND PROPERTY LINENAV_TEST_TARGETS ${target})
endforeach()

# The paper's method end to end (issue 19, point 8): `profile: paper` for the teach's map and
# the repeat from the offset start, one binary per world, each sharing one teach and repeat
# between its tests. It runs in `make test` (label integration); its figures are printed beside
# the default's of the closed-loop binaries above.
foreach(world corridor room)
  set(target paper_mode_${world}_test)
  add_executable(${target} paper_mode_test.cpp)
  target_link_libraries(${target} PRIVATE linenav::sim_loop GTest::gtest GTest::gtest_main)
  target_compile_definitions(${target} PRIVATE LINENAV_WORLD="${world}")
  linenav_target_warnings(${target})
  linenav_apply_sanitizers(${target})
  add_test(NAME integration.paper_mode.${world} COMMAND ${target})
  set_tests_properties(integration.paper_mode.${world} PROPERTIES LABELS integration TIMEOUT 900
                       WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_property(GLOBAL APPEND PROPERTY LINENAV_TEST_TARGETS ${target})
endforeach()
