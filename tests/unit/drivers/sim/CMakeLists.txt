linenav_add_gtest(NAME sim_tests LABELS sim
  SOURCES world_test.cpp kinematics_test.cpp renderer_test.cpp edge_drawing_test.cpp
  DEPS linenav::sim opencv_ximgproc)
