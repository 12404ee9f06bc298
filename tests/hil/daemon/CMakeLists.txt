# SPDX-License-Identifier: MIT
# The daemon on the bench: fault injection (each fault to zero velocity or E_STOP within
# one deadline + 20 ms, measured on the simulated robot's side), the persistent e-stop
# latch and teach mode through linenavctl. One binary, one ctest entry (label hil); the map of
# the room it repeats is the one the fixture hil.room_map teaches (tests/hil/security).
include(${CMAKE_CURRENT_SOURCE_DIR}/../hil_bench.cmake)
linenav_add_hil_bench(NAME daemon SOURCES daemon_faults_test.cpp TIMEOUT 300)
