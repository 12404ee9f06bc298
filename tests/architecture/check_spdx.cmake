# SPDX-License-Identifier: MIT
# cmake -P script: every source, build and script file of the project names its licence in an
# SPDX line within its first three lines. ROOT is the source tree. Fails naming each file that
# does not, so a new file without the header fails CI.
set(candidates CMakeLists.txt)
foreach(dir core drivers pipeline control tools tests cmake packaging systemd conf docs)
  file(GLOB_RECURSE found RELATIVE ${ROOT}
    ${ROOT}/${dir}/*.cpp ${ROOT}/${dir}/*.hpp ${ROOT}/${dir}/*.h ${ROOT}/${dir}/*.c
    ${ROOT}/${dir}/*.cmake ${ROOT}/${dir}/*.sh ${ROOT}/${dir}/*.py ${ROOT}/${dir}/CMakeLists.txt)
  list(APPEND candidates ${found})
endforeach()
set(missing "")
foreach(path IN LISTS candidates)
  # Build trees and anything hidden (.git, editor files) are not the project's sources.
  if(path MATCHES "^(build[^/]*|\\.[^/]*)/" OR path MATCHES "/\\.")
    continue()
  endif()
  file(STRINGS ${ROOT}/${path} head LIMIT_COUNT 3)
  string(FIND "${head}" "SPDX-License-Identifier:" at)
  if(at EQUAL -1)
    list(APPEND missing ${path})
  endif()
endforeach()
list(LENGTH candidates checked)
if(missing)
  list(LENGTH missing count)
  list(JOIN missing "\n  " listed)
  message(FATAL_ERROR "${count} of ${checked} files have no SPDX-License-Identifier line in their first three lines:\n  ${listed}")
endif()
message(STATUS "${checked} files name their licence")
