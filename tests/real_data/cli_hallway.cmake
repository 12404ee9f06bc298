# SPDX-License-Identifier: MIT
# The real corridor through the linenav tool, the commands a user runs: record import,
# map build, localize --json (the summary must reach the all-frames target) and map show.
# Arguments: -DLINENAV=tool -DDATA=mononav-hallway directory -DWORK=scratch directory.
file(REMOVE_RECURSE "${WORK}")

function(run what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
  set(out "${out}" PARENT_SCOPE)
endfunction()

run("record import" ${LINENAV} record import --images ${DATA}/frames --intrinsics ${DATA}/intrinsics.json
    --poses ${DATA}/poses --rate 5 --out ${WORK}/hallway)
if(NOT out MATCHES "^91 frames \\(640x480\\)")
  message(FATAL_ERROR "record import: expected 91 frames of 640x480, got:\n${out}")
endif()

run("map build" ${LINENAV} map build ${WORK}/hallway ${WORK}/map)
if(NOT out MATCHES "91 frames -> ([0-9]+) key images")
  message(FATAL_ERROR "map build: no key image count in:\n${out}")
endif()
set(keys ${CMAKE_MATCH_1})

run("localize" ${LINENAV} localize ${WORK}/map ${WORK}/hallway --json)
string(JSON frames GET "${out}" summary frames)
string(JSON localized GET "${out}" summary localized)
string(JSON adjacent GET "${out}" summary brackets_or_adjacent)
string(JSON bracketed GET "${out}" summary brackets)
string(JSON first_I_P GET "${out}" frames 0 I_P)
message(STATUS "${keys} key images; ${localized}/${frames} localized, ${bracketed} bracketed, ${adjacent} bracketed or adjacent")
if(NOT frames EQUAL 91)
  message(FATAL_ERROR "localize: ${frames} frames in the summary, expected 91")
endif()
math(EXPR need "(91 * 90 + 99) / 100")  # 90 %, rounded up
if(adjacent LESS need)
  message(FATAL_ERROR "localize: ${adjacent} of 91 frames bracketed or adjacent, target ${need}")
endif()
if(NOT first_I_P EQUAL 0)
  message(FATAL_ERROR "localize: frame 0 placed after key image ${first_I_P}")
endif()

run("map show" ${LINENAV} map show ${WORK}/map --out ${WORK}/sheet.png)
file(SIZE ${WORK}/sheet.png sheet_bytes)
if(sheet_bytes LESS 100000)
  message(FATAL_ERROR "map show: ${WORK}/sheet.png has only ${sheet_bytes} bytes")
endif()
