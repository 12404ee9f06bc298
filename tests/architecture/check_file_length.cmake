# SPDX-License-Identifier: MIT
# cmake -P script: no C++ source file of the project is longer than MAX_LINES lines (issue 18:
# a file a reader can hold in mind; a longer one is split along a seam of what it does).
# ROOT is the source tree: in a git checkout the files git tracks (wherever they are), else
# every .cpp .hpp .h .cc below ROOT outside build trees. Fails naming each longer file with
# its length, longest first.
if(NOT DEFINED MAX_LINES)
  set(MAX_LINES 600)
endif()
set(files "")
execute_process(COMMAND git -C ${ROOT} rev-parse --show-toplevel
                OUTPUT_VARIABLE top OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE not_git)
if(NOT not_git)
  file(REAL_PATH "${top}" top)
  file(REAL_PATH "${ROOT}" root)
endif()
if(NOT not_git AND top STREQUAL root)
  execute_process(COMMAND git -C ${ROOT} ls-files -- *.cpp *.hpp *.h *.cc
                  OUTPUT_VARIABLE listed RESULT_VARIABLE failed)
  if(failed)
    message(FATAL_ERROR "git ls-files failed in ${ROOT}")
  endif()
  string(REGEX REPLACE "\n$" "" listed "${listed}")
  string(REPLACE "\n" ";" files "${listed}")
else()
  file(GLOB_RECURSE files RELATIVE ${ROOT} ${ROOT}/*.cpp ${ROOT}/*.hpp ${ROOT}/*.h ${ROOT}/*.cc)
  list(FILTER files EXCLUDE REGEX "^(build[^/]*|\\.[^/]*)/|/\\.")
endif()
set(long "")
foreach(path IN LISTS files)
  if(NOT EXISTS ${ROOT}/${path})
    continue()  # deleted in the working tree, not yet in the index
  endif()
  file(READ ${ROOT}/${path} text)
  string(REGEX MATCHALL "\n" newlines "${text}")
  list(LENGTH newlines lines)
  if(lines GREATER MAX_LINES)
    # Zero-padded so that a text sort puts the longest first.
    string(LENGTH "${lines}" digits)
    math(EXPR pad_len "8 - ${digits}")
    string(SUBSTRING "00000000" 0 ${pad_len} pad)
    list(APPEND long "${pad}${lines} ${path}")
  endif()
endforeach()
list(LENGTH files checked)
if(long)
  list(SORT long ORDER DESCENDING)
  list(LENGTH long count)
  list(TRANSFORM long REPLACE "^0+" "")
  list(JOIN long "\n  " listed)
  message(FATAL_ERROR "${count} of ${checked} C++ files are longer than ${MAX_LINES} lines (lines, file):\n  ${listed}")
endif()
message(STATUS "${checked} C++ files, none longer than ${MAX_LINES} lines")
