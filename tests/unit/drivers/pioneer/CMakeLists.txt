# SPDX-License-Identifier: MIT
linenav_add_gtest(NAME pioneer_tests LABELS pioneer
  SOURCES codec_test.cpp sip_test.cpp transport_test.cpp
  DEPS linenav::pioneer)
