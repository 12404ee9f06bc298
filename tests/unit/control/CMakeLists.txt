# SPDX-License-Identifier: MIT
linenav_add_gtest(NAME control_tests LABELS control
  SOURCES line_interaction_test.cpp ibvs_law_test.cpp lateral_term_test.cpp ibvs_closed_loop_test.cpp speed_profile_test.cpp
    safety_gate_test.cpp outlier_rejection_test.cpp
  DEPS linenav::control linenav::sim)
# Replaces the global operator new to count allocations, so it is a binary of its own
# (it also passes under ASan/UBSan: the replacement allocates with malloc).
linenav_add_gtest(NAME control_no_allocation_tests LABELS control
  SOURCES no_allocation_test.cpp
  DEPS linenav::control)
# GCC flags free() in the replacement operator delete as mismatched with new, although the
# replacement operator new allocates with malloc.
target_compile_options(control_no_allocation_tests PRIVATE -Wno-mismatched-new-delete)
# The obstacle governor, also in a closed loop with the simulated Pioneer's sonar model.
linenav_add_gtest(NAME obstacle_governor_tests LABELS control
  SOURCES obstacle_governor_test.cpp
  DEPS linenav::control linenav::sim_pioneer)
