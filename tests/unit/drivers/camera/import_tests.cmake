# SPDX-License-Identifier: MIT
# Importing image folders as recordings (drivers/camera/image_import.hpp). The helper
# binary runs an import in a separate process so the test can kill it half-way.
add_executable(camera_import_child import_child.cpp)
target_link_libraries(camera_import_child PRIVATE linenav::camera)
linenav_target_warnings(camera_import_child)
linenav_add_gtest(NAME camera_import_tests LABELS camera
  SOURCES import_test.cpp import_png_test.cpp
  DEPS linenav::camera)
add_dependencies(camera_import_tests camera_import_child)
target_compile_definitions(camera_import_tests PRIVATE LINENAV_IMPORT_CHILD="$<TARGET_FILE:camera_import_child>")
