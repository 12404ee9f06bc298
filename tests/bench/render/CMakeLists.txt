# SPDX-License-Identifier: MIT
linenav_add_benchmark(NAME bench_render SOURCES bench_render.cpp DEPS linenav::sim)
