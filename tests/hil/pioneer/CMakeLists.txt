# Bench tests: the real ArcosRobot driver against the simulated Pioneer over a pty (and
# TCP on loopback). Timing-based, so they run serially per binary and take seconds.
linenav_add_gtest(NAME pioneer_bench_tests LABELS "hil;pioneer" TIMEOUT 60
  SOURCES bench_test.cpp
  DEPS linenav::pioneer linenav::sim_pioneer)
