# SPDX-License-Identifier: MIT
# One teach per world for every closed-loop entry below (make test's budget): the fixture
# teach.<world> teaches once, maps the frames with the defaults' builder and with
# `profile: paper`'s, and writes both maps and the taught trajectory into
# ${CMAKE_BINARY_DIR}/teach/<world> (shared_teach.hpp); the entries that require it load them
# (LINENAV_TEACH_DIR in their environment) instead of teaching again. CTest runs the fixture
# first, also when only one of them is selected (ctest -R, ctest -L targets). Run by hand, a
# binary teaches for itself as before.
set(LINENAV_TEACH_DIR ${CMAKE_BINARY_DIR}/teach)
foreach(world corridor room)
  set(target teach_fixture_${world}_test)
  add_executable(${target} teach_fixture_test.cpp)
  target_link_libraries(${target} PRIVATE linenav::sim_loop GTest::gtest GTest::gtest_main)
  target_compile_definitions(${target} PRIVATE LINENAV_WORLD="${world}")
  linenav_target_warnings(${target})
  linenav_apply_sanitizers(${target})
  add_test(NAME integration.teach.${world} COMMAND ${target})
  set_tests_properties(integration.teach.${world} PROPERTIES LABELS integration TIMEOUT 900
                       FIXTURES_SETUP teach_${world} ENVIRONMENT LINENAV_TEACH_DIR=${LINENAV_TEACH_DIR}
                       WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_property(GLOBAL APPEND PROPERTY LINENAV_TEST_TARGETS ${target})
endforeach()
# The entries of `world` that use its shared teach.
function(linenav_use_shared_teach world)
  set_tests_properties(${ARGN} PROPERTIES FIXTURES_REQUIRED teach_${world}
                       ENVIRONMENT LINENAV_TEACH_DIR=${LINENAV_TEACH_DIR})
endfunction()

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
  linenav_use_shared_teach(${world} integration.closed_loop.${world})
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
    linenav_use_shared_teach(room integration.closed_loop.room.perturbed)
  else()
    add_test(NAME integration.closed_loop.corridor.blur COMMAND ${target}
             --gtest_filter=ClosedLoop.PerturbedRepeatCompletesWithMotionBlur)
    set_tests_properties(integration.closed_loop.corridor.blur PROPERTIES LABELS integration TIMEOUT 900
                         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    linenav_use_shared_teach(corridor integration.closed_loop.corridor.blur)
  endif()
  # The whole binary holds the issue's bounds, the perturbed repeats included. It runs with
  # `make targets`, never silently: label "targets" is only excluded from `make test`. The
  # corridor's (teach, offset repeat, five perturbed repeats) needs ~9 minutes of CPU.
  add_test(NAME targets.closed_loop.${world} COMMAND ${target})
  set_tests_properties(targets.closed_loop.${world} PROPERTIES LABELS targets TIMEOUT 2400
                       WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  linenav_use_shared_teach(${world} targets.closed_loop.${world})
  set_property(GLOBAL APPEND PROPERTY LINENAV_TEST_TARGETS ${target})
endforeach()

# The paper's method end to end (issue 19, point 8): `profile: paper` for the teach's map and
# the repeat from the offset start, one binary per world; the map is the paper builder's of the
# world's shared teach (fixture teach.<world> above), and one repeat is shared between its
# tests. It runs in `make test` (label integration); its figures are printed beside the
# default's of the closed-loop binaries above.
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
  linenav_use_shared_teach(${world} integration.paper_mode.${world})
  set_property(GLOBAL APPEND PROPERTY LINENAV_TEST_TARGETS ${target})
endforeach()

# Issue 19 points 2-4 in closed loop in a small world made for them
# (tests/integration/worlds/lockers.yaml: a right turn facing five identical lockers, the
# route ending at a row of lockers, a teach that slows down and stands at the end): one teach,
# two maps, two repeats at 10 fps.
add_executable(lockers_test lockers_test.cpp)
target_link_libraries(lockers_test PRIVATE linenav::sim_loop GTest::gtest GTest::gtest_main)
linenav_target_warnings(lockers_test)
linenav_apply_sanitizers(lockers_test)
add_test(NAME integration.lockers COMMAND lockers_test)
set_tests_properties(integration.lockers PROPERTIES LABELS integration TIMEOUT 900
                     WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_property(GLOBAL APPEND PROPERTY LINENAV_TEST_TARGETS lockers_test)

# Generated worlds (issue 19 point 5; generated_worlds_test.cpp): teach like a person, map,
# repeat from an offset start in gen:1 .. gen:20, one ctest entry per world so `ctest -j`
# spreads them, then the table and the targets over all twenty (it runs after them and reads
# their figures from ${CMAKE_BINARY_DIR}/targets/generated_worlds; `make targets` prints it).
# Three short worlds chosen by their features (the first of gen:N:short, N = 1, 2, ... with
# a U-turn; with a T-junction passed through and lockers at a turn; with a bare stretch and a
# lighting change) check the same bounds each.
set(LINENAV_QUICK_SEED_U 3)
set(LINENAV_QUICK_SEED_T 2)
set(LINENAV_QUICK_SEED_BARE 8)
add_executable(generated_worlds_test generated_worlds_test.cpp)
target_link_libraries(generated_worlds_test PRIVATE linenav::sim_loop GTest::gtest GTest::gtest_main)
target_compile_definitions(generated_worlds_test PRIVATE
  LINENAV_RESULTS_DIR="${CMAKE_BINARY_DIR}/targets/generated_worlds"
  QUICK_SEED_U=${LINENAV_QUICK_SEED_U} QUICK_SEED_T=${LINENAV_QUICK_SEED_T} QUICK_SEED_BARE=${LINENAV_QUICK_SEED_BARE})
linenav_target_warnings(generated_worlds_test)
linenav_apply_sanitizers(generated_worlds_test)
set(seed_tests)
foreach(seed RANGE 1 20)
  add_test(NAME targets.generated.gen_${seed} COMMAND generated_worlds_test
           --gtest_filter=Seeds/GeneratedWorld.RunsAndRecords/gen_${seed})
  set_tests_properties(targets.generated.gen_${seed} PROPERTIES LABELS targets TIMEOUT 3600
                       WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  list(APPEND seed_tests targets.generated.gen_${seed})
endforeach()
add_test(NAME targets.generated.table COMMAND generated_worlds_test --gtest_filter=Table.*)
set_tests_properties(targets.generated.table PROPERTIES LABELS targets DEPENDS "${seed_tests}" TIMEOUT 60
                     WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
# The three short worlds, picked by the rule above before any was run, one ctest entry each
# so `ctest -j` spreads them. They do not meet issue 19 point 5's bounds yet (gen:3 short
# ends 5 m before the end, RMS 29 cm; gen:2 and gen:8 lost 6 m before it after a person-like
# teach gave 33-62 key images per metre), so they are targets, printed by `make targets`;
# they move to `make test` (label integration) when they pass, with the same bounds.
foreach(seed ${LINENAV_QUICK_SEED_U} ${LINENAV_QUICK_SEED_T} ${LINENAV_QUICK_SEED_BARE})
  add_test(NAME targets.generated.gen_${seed}_short COMMAND generated_worlds_test
           --gtest_filter=Quick/QuickWorld.MeetsTheBounds/gen_${seed}_short)
  set_tests_properties(targets.generated.gen_${seed}_short PROPERTIES LABELS targets TIMEOUT 900
                       WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endforeach()
# The forward-only reference of a person-like teach: kinematics only, well under a second.
add_test(NAME integration.generated.progress_path COMMAND generated_worlds_test --gtest_filter=ProgressPath.*)
set_tests_properties(integration.generated.progress_path PROPERTIES LABELS integration TIMEOUT 120
                     WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_property(GLOBAL APPEND PROPERTY LINENAV_TEST_TARGETS generated_worlds_test)

# Routes that branch (issue 20 points 3 and 4; branching_routes_test.cpp): in the first short
# generated world with a side branch, teach A-B, teach a branch from a place of that map,
# merge, repeat A-B and A-C through the junction along planned routes, and A-C taught in one
# go for comparison: three teaches and three repeats on short arms.
set(LINENAV_TEE_SEED 2)
add_executable(branching_routes_test branching_routes_test.cpp)
target_link_libraries(branching_routes_test PRIVATE linenav::sim_loop GTest::gtest GTest::gtest_main)
target_compile_definitions(branching_routes_test PRIVATE TEE_SEED=${LINENAV_TEE_SEED})
linenav_target_warnings(branching_routes_test)
linenav_apply_sanitizers(branching_routes_test)
# In make test: the join, the plans, and both planned repeats within issue 19 point 5's
# bounds: two teaches and two repeats at 20 fps, 47 s of CPU measured (user time, the
# machine shared).
add_test(NAME integration.branching_routes COMMAND branching_routes_test
         --gtest_filter=BranchingRoutes.BothRoutesMeetTheBoundsThroughTheJunction)
set_tests_properties(integration.branching_routes PROPERTIES LABELS integration TIMEOUT 900
                     WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
# The comparison with A-C taught in one go (a third teach and repeat) prints the three
# repeats side by side with `make targets`.
add_test(NAME targets.branching_routes COMMAND branching_routes_test)
set_tests_properties(targets.branching_routes PROPERTIES LABELS targets TIMEOUT 1800
                     WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_property(GLOBAL APPEND PROPERTY LINENAV_TEST_TARGETS branching_routes_test)
