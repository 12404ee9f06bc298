# SPDX-License-Identifier: MIT
# Installs the build into a scratch prefix, then configures, builds and runs a tiny
# outside project that does find_package(linenav CONFIG REQUIRED).
add_test(NAME InstallConsumerBuildsAgainstPackage
  COMMAND ${CMAKE_COMMAND}
          -DBUILD_DIR=${PROJECT_BINARY_DIR}
          -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer-work
          -DGENERATOR=${CMAKE_GENERATOR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
set_tests_properties(InstallConsumerBuildsAgainstPackage PROPERTIES LABELS "install;no-sanitize" TIMEOUT 600
                     RUN_SERIAL TRUE)
