# SPDX-License-Identifier: MIT
# The systemd unit, the service user and group, its directories and the gamepad's udev rule.
#
# linenavd.service in the source tree is a complete unit for the /usr prefix (so that
# `systemd-analyze security --offline=yes systemd/linenavd.service` judges the real thing);
# the installed copy is configured from it with ExecStart and the configuration file under
# this build's install prefix.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/linenavd.service)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/linenavd.service unit_text)
string(REPLACE "ExecStart=/usr/bin/linenavd --config /etc/linenav/"
               "ExecStart=@CMAKE_INSTALL_FULL_BINDIR@/linenavd --config @CMAKE_INSTALL_FULL_SYSCONFDIR@/linenav/"
               unit_text "${unit_text}")
if(NOT unit_text MATCHES "ExecStart=@CMAKE_INSTALL_FULL_BINDIR@/linenavd")
  message(FATAL_ERROR "systemd/linenavd.service: no 'ExecStart=/usr/bin/linenavd --config /etc/linenav/' to configure")
endif()
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/linenavd.service.in "${unit_text}")
configure_file(${CMAKE_CURRENT_BINARY_DIR}/linenavd.service.in ${CMAKE_CURRENT_BINARY_DIR}/linenavd.service @ONLY)
set(LINENAV_CONFIGURED_UNIT ${CMAKE_CURRENT_BINARY_DIR}/linenavd.service CACHE INTERNAL "the unit as installed")

install(FILES ${CMAKE_CURRENT_BINARY_DIR}/linenavd.service DESTINATION lib/systemd/system)
install(FILES linenav.sysusers.conf DESTINATION lib/sysusers.d RENAME linenav.conf)
install(FILES linenav.tmpfiles.conf DESTINATION lib/tmpfiles.d RENAME linenav.conf)
install(FILES 70-linenav.rules DESTINATION lib/udev/rules.d)
