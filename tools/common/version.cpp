// SPDX-License-Identifier: MIT
#include "linenav/tools/common/version.hpp"

namespace linenav::tools::version {

std::string line(std::string_view tool) {
  std::string out(tool);
  for (const char* part : {" ", kProject, " (commit ", kCommit, ", ", kBuildType, ", ", kCompiler, ")"})
    out.append(part);
  return out;
}

}  // namespace linenav::tools::version
