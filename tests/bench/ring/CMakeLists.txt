# SPDX-License-Identifier: MIT
find_package(Boost REQUIRED)
linenav_add_benchmark(NAME bench_ring SOURCES bench_ring.cpp DEPS linenav::core Boost::headers)
