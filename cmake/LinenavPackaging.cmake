# SPDX-License-Identifier: MIT
# CPack: `make package` (or `cpack` in a build tree) makes a Debian package of exactly what
# `cmake --install` installs: binaries, libraries, headers, the CMake package, the
# configuration as a conffile, the systemd unit and whatever else systemd/ installs,
# man pages, bash completions, README and licence. Dependencies come from the binaries'
# shared libraries (dpkg-shlibdeps); the -dev packages a find_package(linenav) consumer
# needs are suggested, not required, so a robot laptop gets the runtime libraries only.
#
# Our own libraries are static, so the binaries need nothing of ours at run time: the
# package's tools run from any root (the package test runs them from a `dpkg -x` tree).
set(LINENAV_PACKAGE_MAINTAINER "linenav maintainers <linenav@example.org>"
    CACHE STRING "Maintainer field of the Debian package")

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME linenav)
set(CPACK_PACKAGE_VENDOR "the linenav authors")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "teach-and-repeat visual navigation from line segments (Pioneer 3DX)")
string(CONCAT CPACK_PACKAGE_DESCRIPTION
    "linenav lets a mobile robot with one forward camera follow a path it was shown once, using only 2D line "
    "segments in images (Bista, Robuffo Giordano and Chaumette, RA-L 2016). The package holds the real-time "
    "daemon linenavd and its systemd unit, the status client linenavctl, the offline and bring-up tool linenav, "
    "and the libraries, headers and CMake package to build against linenav.")
set(CPACK_RESOURCE_FILE_LICENSE ${PROJECT_SOURCE_DIR}/LICENSE)
set(CPACK_STRIP_FILES TRUE)
set(CPACK_PACKAGE_CHECKSUM SHA256)

set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # linenav_0.1.0_amd64.deb
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "${LINENAV_PACKAGE_MAINTAINER}")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
string(CONCAT CPACK_DEBIAN_PACKAGE_SUGGESTS
       "libopencv-dev, libopencv-contrib-dev, libeigen3-dev, libaravis-dev, libusb-1.0-0-dev, libspdlog-dev, "
       "libfmt-dev, libyaml-cpp-dev, nlohmann-json3-dev, libsystemd-dev, aravis-tools")

# Maintainer scripts and the conffile list, with the paths this configuration installs.
set(LINENAV_DEB_DIR ${PROJECT_BINARY_DIR}/packaging/debian)
foreach(script postinst prerm postrm)
  configure_file(${PROJECT_SOURCE_DIR}/packaging/debian/${script} ${LINENAV_DEB_DIR}/${script} @ONLY
                 FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ
                                  WORLD_EXECUTE)
endforeach()
file(WRITE ${LINENAV_DEB_DIR}/conffiles "/etc/linenav/linenavd.yaml\n")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${LINENAV_DEB_DIR}/conffiles ${LINENAV_DEB_DIR}/postinst ${LINENAV_DEB_DIR}/prerm ${LINENAV_DEB_DIR}/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION TRUE)

# `make package_source`: a tarball without .git or build trees (its --version says
# "commit unknown" unless configured with -DLINENAV_GIT_COMMIT=...).
set(CPACK_SOURCE_GENERATOR TGZ)
set(CPACK_SOURCE_PACKAGE_FILE_NAME linenav-${PROJECT_VERSION})
set(CPACK_SOURCE_IGNORE_FILES "/\\\\.git/" "/\\\\.git$" "/build[^/]*/" "/\\\\.cache/" "~$")

include(CPack)
