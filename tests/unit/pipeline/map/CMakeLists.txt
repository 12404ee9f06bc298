linenav_add_gtest(NAME map_tests LABELS map
  SOURCES switching_test.cpp
  DEPS linenav::map)
