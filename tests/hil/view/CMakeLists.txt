# SPDX-License-Identifier: MIT
# The live view on the daemon's bench: a repeat of the room (the map the fixture hil.room_map
# teaches) served over HTTP, frames decoded with the overlay checked, and `linenavctl view
# --out` saving them. One ctest entry, about 10 s (most of it the bench's start and the
# repeat's initial localization).
include(${CMAKE_CURRENT_SOURCE_DIR}/../hil_bench.cmake)
linenav_add_hil_bench(NAME view SOURCES view_test.cpp DEPS opencv_imgcodecs TIMEOUT 120)
