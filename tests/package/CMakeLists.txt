# SPDX-License-Identifier: MIT
# The installed documentation and the Debian package.
get_property(man_dir GLOBAL PROPERTY LINENAV_MAN_DIR)

# Every command of every tool (found by walking --help, not by the generator's own walk)
# has its section in the tool's generated man page, and the exit codes are in both.
add_test(NAME ManPagesNameEveryCommand
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/man_pages_test.sh ${man_dir}
          $<TARGET_FILE:linenav> $<TARGET_FILE:linenavd> $<TARGET_FILE:linenavctl>)
set_tests_properties(ManPagesNameEveryCommand PROPERTIES LABELS package TIMEOUT 60)

# `cpack` on this build tree, then the .deb's contents (dpkg-deb -c, its control files) and
# its tools run from a `dpkg -x` root. dpkg-deb is part of every Debian system; the test is
# registered only where it exists (and dpkg-shlibdeps and file, which CPack runs: the
# "package" list of tools/install-deps).
find_program(LINENAV_DPKG_DEB dpkg-deb)
find_program(LINENAV_DPKG_SHLIBDEPS dpkg-shlibdeps)
find_program(LINENAV_FILE file)
if(LINENAV_DPKG_DEB AND LINENAV_DPKG_SHLIBDEPS AND LINENAV_FILE)
  add_test(NAME DebianPackageInstallsAndRuns
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/package_test.sh ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/work
            ${PROJECT_VERSION} ${PROJECT_SOURCE_DIR} ${CMAKE_CPACK_COMMAND})
  set_tests_properties(DebianPackageInstallsAndRuns PROPERTIES LABELS "package;no-sanitize" TIMEOUT 600)
else()
  message(STATUS "linenav: dpkg-deb, dpkg-shlibdeps or file missing (tools/install-deps package): "
                 "the Debian package test is not registered")
endif()
