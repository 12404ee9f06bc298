// SPDX-License-Identifier: MIT
// What yaml-cpp 0.7 accepts but a person never means, found before the text is parsed or
// in the parsed tree: a quoted value that is never closed (yaml-cpp reads everything up to
// the next quote, or the end of the file, into it, so the keys after it vanish silently)
// and a key given twice in one mapping (yaml-cpp keeps the first and drops the other).
// YamlReader::fromString refuses both with the file, the line and the key path.
#pragma once

#include <yaml-cpp/yaml.h>

#include <optional>
#include <string>
#include <string_view>

namespace linenav::core {

struct YamlTextProblem {
  int line = 0;          // 1-based
  std::string key_path;  // e.g. camera.uri; empty when the value has no key
  std::string what;
};

// A single- or double-quoted scalar that is not closed on the line it opens on. Our files
// (config, worlds, maps, recordings) never need a quoted value over several lines, so that
// is treated as an unterminated quote: the scan is a line lexer that knows comments, flow
// collections and block scalars (| and >), whose content it skips.
[[nodiscard]] std::optional<YamlTextProblem> findOpenQuote(std::string_view text);

// The first key that appears twice in one mapping, anywhere in the tree.
[[nodiscard]] std::optional<YamlTextProblem> findDuplicateKey(const YAML::Node& root);

}  // namespace linenav::core
