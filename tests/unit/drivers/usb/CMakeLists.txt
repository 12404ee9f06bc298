# SPDX-License-Identifier: MIT
# Gamepad decoding, teleop rules, the reader thread over a fake link, libusb smoke tests.
# "concurrency": the reader thread and its seqlock are worth a TSan run.
linenav_add_gtest(NAME usb_tests LABELS "drivers;usb;concurrency"
  SOURCES gamepad_report_test.cpp teleop_test.cpp gamepad_test.cpp gamepad_supervisor_test.cpp libusb_smoke_test.cpp
  DEPS linenav::usb)
