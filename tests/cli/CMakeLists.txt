# SPDX-License-Identifier: MIT
# The command-line conventions of the three tools (tools/common/cli.hpp): --version, a
# mistyped command or option named with a suggestion at every level, exit codes, --json on
# the reporting commands, progress without '\r' off a terminal, the bash completion.
get_property(completion_dir GLOBAL PROPERTY LINENAV_COMPLETION_DIR)
add_test(NAME CliConventionsOfTheThreeTools
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_conventions_test.sh $<TARGET_FILE:linenav> $<TARGET_FILE:linenavd>
          $<TARGET_FILE:linenavctl> ${completion_dir} ${CMAKE_CURRENT_BINARY_DIR}/work ${CMAKE_COMMAND}
          ${CMAKE_CURRENT_SOURCE_DIR}/check_json.cmake ${PROJECT_VERSION}
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(CliConventionsOfTheThreeTools PROPERTIES LABELS cli TIMEOUT 300)
