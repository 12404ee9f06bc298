# SPDX-License-Identifier: MIT
linenav_add_benchmark(NAME bench_import SOURCES bench_import.cpp DEPS linenav::camera linenav::sim)
