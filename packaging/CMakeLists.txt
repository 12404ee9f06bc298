# SPDX-License-Identifier: MIT
# What a system install carries beyond the binaries, libraries and headers: man pages and
# bash completions generated from the tools' own command trees at build time, the
# configuration in /etc/linenav, and the documentation the unit's Documentation= names.
# The Debian package (cmake/LinenavPackaging.cmake) takes exactly what these rules install.

set(generated ${CMAKE_CURRENT_BINARY_DIR})
# The generators run the tools just built; under LINENAV_SANITIZE a leak report at exit
# (from a library's static state) must not fail the build.
set(run_tool ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=0)
find_program(LINENAV_GZIP gzip)
set(doc_outputs "")
foreach(entry linenav:1 linenavd:8 linenavctl:1)
  string(REPLACE ":" ";" entry ${entry})
  list(GET entry 0 tool)
  list(GET entry 1 section)
  set(page ${generated}/man/${tool}.${section})
  set(completion ${generated}/bash-completion/${tool})
  add_custom_command(OUTPUT ${page}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${generated}/man
    COMMAND ${run_tool} $<TARGET_FILE:${tool}> --generate-man ${page}
    DEPENDS ${tool}
    COMMENT "Man page ${tool}(${section}) from ${tool}'s command tree"
    VERBATIM)
  add_custom_command(OUTPUT ${completion}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${generated}/bash-completion
    COMMAND ${run_tool} $<TARGET_FILE:${tool}> --generate-bash-completion ${completion}
    DEPENDS ${tool}
    COMMENT "Bash completion of ${tool}"
    VERBATIM)
  list(APPEND doc_outputs ${page} ${completion})
  # Debian installs man pages compressed (gzip -9n: no name or time stamp, reproducible).
  if(LINENAV_GZIP)
    add_custom_command(OUTPUT ${page}.gz
      COMMAND ${CMAKE_COMMAND} -DGZIP=${LINENAV_GZIP} -DIN=${page} -DOUT=${page}.gz
              -P ${PROJECT_SOURCE_DIR}/cmake/LinenavGzip.cmake
      DEPENDS ${page} ${PROJECT_SOURCE_DIR}/cmake/LinenavGzip.cmake
      VERBATIM)
    list(APPEND doc_outputs ${page}.gz)
    install(FILES ${page}.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man${section})
  else()
    install(FILES ${page} DESTINATION ${CMAKE_INSTALL_MANDIR}/man${section})
  endif()
  install(FILES ${completion} DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions)
endforeach()
add_custom_target(linenav_docs ALL DEPENDS ${doc_outputs})
set_property(GLOBAL PROPERTY LINENAV_MAN_DIR ${generated}/man)
set_property(GLOBAL PROPERTY LINENAV_COMPLETION_DIR ${generated}/bash-completion)

install(FILES ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR}/LICENSE DESTINATION ${CMAKE_INSTALL_DOCDIR})
# Debian's name for the licence, where policy says to look for it.
install(FILES ${PROJECT_SOURCE_DIR}/LICENSE DESTINATION ${CMAKE_INSTALL_DOCDIR} RENAME copyright)

# The daemon's configuration. /etc/linenav when installing to /usr (the package, a
# distribution), PREFIX/etc/linenav otherwise (/usr/local/etc, a scratch prefix): decided at
# install time, so `cmake --install --prefix DIR` never writes outside DIR.
install(CODE "set(linenav_conf_source \"${PROJECT_SOURCE_DIR}/conf/linenavd.yaml\")")
install(CODE [[
  if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
    set(linenav_conf_dir "/etc/linenav")
  else()
    set(linenav_conf_dir "${CMAKE_INSTALL_PREFIX}/etc/linenav")
  endif()
  # file(INSTALL) puts DESTDIR (CPack's staging root) in front itself.
  file(INSTALL DESTINATION "${linenav_conf_dir}" TYPE FILE FILES "${linenav_conf_source}")
]])

# `cmake --install --strip` and the package (CPACK_STRIP_FILES) strip the executables;
# CMake leaves static libraries alone, so their debug sections (200 MB in a RelWithDebInfo
# tree) are stripped here, as dh_strip does for a Debian -dev package.
if(CMAKE_STRIP)
  install(CODE "set(linenav_strip \"${CMAKE_STRIP}\")\nset(linenav_libdir \"${CMAKE_INSTALL_LIBDIR}\")")
  install(CODE [[
    if(CMAKE_INSTALL_DO_STRIP)
      file(GLOB linenav_archives "$ENV{DESTDIR}${CMAKE_INSTALL_PREFIX}/${linenav_libdir}/liblinenav_*.a")
      foreach(archive IN LISTS linenav_archives)
        execute_process(COMMAND "${linenav_strip}" --strip-debug "${archive}" RESULT_VARIABLE rc)
        if(NOT rc EQUAL 0)
          message(FATAL_ERROR "${linenav_strip} --strip-debug ${archive} failed (${rc})")
        endif()
      endforeach()
    endif()
  ]])
endif()
