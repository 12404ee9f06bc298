// SPDX-License-Identifier: MIT
// The man page texts of the three tools (what their command trees do not say: a
// description, the exit codes, the files), kept here so that each tool's main() adds only
// one call.
#pragma once

#include "linenav/tools/common/cli.hpp"

namespace linenav::tools {

[[nodiscard]] ToolDoc linenavDoc();
[[nodiscard]] ToolDoc linenavdDoc();
[[nodiscard]] ToolDoc linenavctlDoc();

}  // namespace linenav::tools
