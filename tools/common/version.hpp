// SPDX-License-Identifier: MIT
// What `--version` prints in every linenav tool: the CMake project version and the git
// commit the binary was built from ("unknown" from a tarball without .git), written at build
// time by cmake/LinenavVersion.cmake.
#pragma once

#include <string>
#include <string_view>

namespace linenav::tools::version {

extern const char* const kProject;    // "0.1.0", project(VERSION) in the top CMakeLists.txt
extern const char* const kCommit;     // "c7086af1b2c3", "c7086af1b2c3-modified" or "unknown"
extern const char* const kBuildType;  // CMAKE_BUILD_TYPE
extern const char* const kCompiler;   // "GNU 12.2.0"

// "linenav 0.1.0 (commit c7086af1b2c3, Release, GNU 12.2.0)"
[[nodiscard]] std::string line(std::string_view tool);

}  // namespace linenav::tools::version
