# SPDX-License-Identifier: MIT
# Real-device camera drivers: calibration, URI parsing, V4L2, Aravis against the in-process
# fake GigE Vision camera.
linenav_add_gtest(NAME camera_devices_tests LABELS "drivers;camera"
  SOURCES calibration_test.cpp board_calibration_test.cpp v4l2_camera_test.cpp
  DEPS linenav::camera)

# The fake GigE Vision camera listens on 127.0.0.1:3956, which only one process can hold,
# and the frame-rate and loss-timing checks need the CPU they measure (the fake camera
# skips frame slots when its thread is starved by stress tests running beside it): these
# tests run serially, with nothing else from the suite beside them.
add_executable(camera_gige_tests aravis_camera_test.cpp fake_gige_test.cpp)
target_link_libraries(camera_gige_tests PRIVATE linenav::camera PkgConfig::ARAVIS GTest::gtest GTest::gmock GTest::gtest_main)
linenav_target_warnings(camera_gige_tests)
linenav_apply_sanitizers(camera_gige_tests)
gtest_discover_tests(camera_gige_tests DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS "drivers;camera;gige" TIMEOUT 120 RUN_SERIAL TRUE
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_property(GLOBAL APPEND PROPERTY LINENAV_TEST_TARGETS camera_gige_tests)

# Grabbing from a real V4L2 device: only where one exists when the build is configured.
file(GLOB video_devices /dev/video*)
if(video_devices)
  list(GET video_devices 0 first_video_device)
  linenav_add_gtest(NAME camera_v4l2_device_tests LABELS "drivers;camera;hardware"
    SOURCES v4l2_device_test.cpp
    DEPS linenav::camera)
  target_compile_definitions(camera_v4l2_device_tests PRIVATE LINENAV_V4L2_DEVICE="${first_video_device}")
endif()
