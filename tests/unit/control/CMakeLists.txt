linenav_add_gtest(NAME control_tests LABELS control
  SOURCES line_interaction_test.cpp ibvs_law_test.cpp ibvs_closed_loop_test.cpp speed_profile_test.cpp
    safety_gate_test.cpp
  DEPS linenav::control linenav::sim)
