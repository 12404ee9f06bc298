# SPDX-License-Identifier: MIT
# The deadline profile's report: percentiles, JSON keys, text and PNG from known histograms.
linenav_add_gtest(NAME pipeline_profile_tests LABELS pipeline
  SOURCES profile_report_test.cpp
  DEPS linenav::profile opencv_imgcodecs)
