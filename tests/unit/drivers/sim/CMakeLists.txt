# SPDX-License-Identifier: MIT
linenav_add_gtest(NAME sim_tests LABELS sim
  SOURCES world_test.cpp kinematics_test.cpp renderer_test.cpp edge_drawing_test.cpp teach_test.cpp
          perturb_test.cpp world_gen_test.cpp
  DEPS linenav::sim opencv_ximgproc)
# The replay camera and recordings live in drivers/camera, the simulated camera in
# drivers/sim/camera; their tests sit in
# tests/unit/drivers/camera (sim_*, replay_*, recording_*) and are built here so the
# camera test folder stays free for the other camera drivers.
linenav_add_gtest(NAME sim_camera_tests LABELS "sim;camera"
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/../camera/recording_test.cpp
          ${CMAKE_CURRENT_SOURCE_DIR}/../camera/sim_camera_test.cpp
          ${CMAKE_CURRENT_SOURCE_DIR}/../camera/replay_camera_test.cpp
          ${CMAKE_CURRENT_SOURCE_DIR}/../camera/sim_recording_test.cpp
  DEPS linenav::camera linenav::sim_camera linenav::devices_sim)
# The simulated Pioneer's sonar model lives in drivers/sim/pioneer (it needs the robot
# model's transducers); its unit tests need no pty.
linenav_add_gtest(NAME sim_sonar_tests LABELS sim
  SOURCES sim_sonar_test.cpp
  DEPS linenav::sim_pioneer)
