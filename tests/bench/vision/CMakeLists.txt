# SPDX-License-Identifier: MIT
linenav_add_benchmark(NAME bench_vision SOURCES bench_vision.cpp DEPS linenav::matching linenav::features opencv_imgproc)
target_include_directories(bench_vision PRIVATE ${PROJECT_SOURCE_DIR}/tests/unit/pipeline/matching)
# Single-frame detection and matching counts on the poses of a repeat trace (see the file).
add_executable(percep_probe percep_probe.cpp)
target_link_libraries(percep_probe PRIVATE linenav::sim_loop CLI11::CLI11)
linenav_target_warnings(percep_probe)
