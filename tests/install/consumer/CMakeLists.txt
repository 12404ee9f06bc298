# SPDX-License-Identifier: MIT
# An outside project using an installed linenav.
cmake_minimum_required(VERSION 3.25)
project(linenav_consumer LANGUAGES CXX)
find_package(linenav CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE linenav::linenav)
