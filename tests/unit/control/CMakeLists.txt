linenav_add_gtest(NAME control_tests LABELS control
  SOURCES line_interaction_test.cpp
  DEPS linenav::control linenav::sim)
