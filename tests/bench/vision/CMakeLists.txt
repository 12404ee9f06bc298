linenav_add_benchmark(NAME bench_vision SOURCES bench_vision.cpp DEPS linenav::matching linenav::features opencv_imgproc)
target_include_directories(bench_vision PRIVATE ${PROJECT_SOURCE_DIR}/tests/unit/pipeline/matching)
