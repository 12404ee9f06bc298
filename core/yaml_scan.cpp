// SPDX-License-Identifier: MIT
// The checks yaml-cpp 0.7 does not make; see yaml_scan.hpp.
#include "linenav/core/yaml_scan.hpp"

#include <algorithm>
#include <map>
#include <vector>

namespace linenav::core {

namespace {

constexpr std::size_t npos = std::string_view::npos;

bool blank(char c) {
  return c == ' ' || c == '\t';
}

std::string_view trim(std::string_view s) {
  const std::size_t b = s.find_first_not_of(" \t");
  if (b == npos) return {};
  const std::size_t e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

std::string join(const std::string& path, std::string_view key) {
  if (key.empty()) return path;
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}

// Index of the quote closing the one at `open`, or npos when the line ends first.
std::size_t closingQuote(std::string_view line, std::size_t open) {
  const char q = line[open];
  for (std::size_t i = open + 1; i < line.size(); ++i) {
    if (q == '"' && line[i] == '\\') {
      ++i;  // an escaped character, the quote included
    } else if (line[i] == q) {
      if (q == '\'' && i + 1 < line.size() && line[i + 1] == '\'') {
        ++i;  // '' is a quote inside a single-quoted scalar
      } else {
        return i;
      }
    }
  }
  return npos;
}

// A block mapping key at `p`: the index of its ':' (followed by a blank or the line's end),
// or npos when the line holds no key there.
std::size_t keyColon(std::string_view line, std::size_t p) {
  std::size_t i = p;
  if (i < line.size() && (line[i] == '"' || line[i] == '\'')) {
    i = closingQuote(line, i);
    if (i == npos) return npos;
    ++i;
    while (i < line.size() && blank(line[i])) ++i;
    return (i < line.size() && line[i] == ':') ? i : npos;
  }
  if (i < line.size() && (line[i] == '[' || line[i] == '{' || line[i] == '#')) return npos;
  for (; i < line.size(); ++i) {
    if (line[i] == '#' && i > p && blank(line[i - 1])) return npos;
    if (line[i] == ':' && (i + 1 == line.size() || blank(line[i + 1]))) return i;
  }
  return npos;
}

}  // namespace

std::optional<YamlTextProblem> findOpenQuote(std::string_view text) {
  struct Level {
    std::size_t column;
    std::string key;
  };
  std::vector<Level> keys;  // the block mapping keys enclosing the current line
  int flow_depth = 0;
  std::string flow_path;                    // key path where the open flow collection began
  std::optional<std::size_t> block_scalar;  // lines indented more than this are a | or > scalar's content
  int line_no = 0;
  for (std::size_t pos = 0; pos <= text.size();) {
    const std::size_t eol = std::min(text.find('\n', pos), text.size());
    std::string_view line = text.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const std::size_t indent = line.find_first_not_of(' ');
    if (indent == npos) continue;
    if (block_scalar) {
      if (indent > *block_scalar) continue;
      block_scalar.reset();
    }
    std::size_t p = indent;
    std::string line_path;
    if (flow_depth == 0) {
      if (line[p] == '#') continue;
      while (p < line.size() && line[p] == '-' && (p + 1 == line.size() || blank(line[p + 1]))) {
        p = line.find_first_not_of(" \t", p + 1);
        if (p == npos) p = line.size();
      }
      while (!keys.empty() && keys.back().column >= p) keys.pop_back();
      const std::string parent = keys.empty() ? std::string() : [&keys] {
        std::string s;
        for (const Level& l : keys) s = join(s, l.key);
        return s;
      }();
      const std::size_t colon = keyColon(line, p);
      if (colon != npos) {
        std::string_view key = trim(line.substr(p, colon - p));
        if (key.size() >= 2 && (key.front() == '"' || key.front() == '\'')) key = key.substr(1, key.size() - 2);
        line_path = join(parent, key);
        keys.push_back({p, std::string(key)});
        p = colon + 1;
      } else {
        line_path = parent;
      }
    }
    // The rest of the line: `start` says a scalar may begin at the next non-blank character.
    bool start = true;
    std::size_t token = npos;  // where the plain scalar being read began (flow keys)
    std::string flow_key;
    for (; p < line.size(); ++p) {
      const char c = line[p];
      if (blank(c)) continue;
      if (c == '#' && (p == 0 || blank(line[p - 1]))) break;
      if (start && (c == '"' || c == '\'')) {
        const std::size_t close = closingQuote(line, p);
        if (close == npos) {
          const std::string path = flow_depth > 0 ? join(flow_path, flow_key) : line_path;
          return YamlTextProblem{line_no, path,
                                 std::string("the ") + (c == '"' ? "double" : "single") +
                                     " quote opening this value is not closed on its line"};
        }
        p = close;
        start = false;
        continue;
      }
      if (start && (c == '!' || c == '&')) {  // a tag or an anchor before the value
        while (p + 1 < line.size() && !blank(line[p + 1])) ++p;
        continue;
      }
      if (start && flow_depth == 0 && (c == '|' || c == '>')) {
        block_scalar = indent;
        break;
      }
      if ((c == '[' || c == '{') && (start || flow_depth > 0)) {
        if (flow_depth == 0) flow_path = line_path;
        ++flow_depth;
        start = true;
        flow_key.clear();
        continue;
      }
      if (flow_depth > 0 && (c == ']' || c == '}')) {
        --flow_depth;
        start = false;
        continue;
      }
      if (flow_depth > 0 && c == ',') {
        start = true;
        flow_key.clear();
        continue;
      }
      if (c == ':' &&
          (p + 1 == line.size() || blank(line[p + 1]) ||
           (flow_depth > 0 && (line[p + 1] == ',' || line[p + 1] == '}' || (p > 0 && line[p - 1] == '"'))))) {
        if (flow_depth > 0 && token != npos) flow_key = std::string(trim(line.substr(token, p - token)));
        token = npos;
        start = true;
        continue;
      }
      if (start && (c == '-' || c == '?') && (p + 1 == line.size() || blank(line[p + 1]))) continue;
      if (start) token = p;
      start = false;
    }
  }
  return std::nullopt;
}

namespace {

std::optional<YamlTextProblem> duplicateIn(const YAML::Node& node, const std::string& path) {
  if (node.IsMap()) {
    std::map<std::string, int> first_line;
    for (const auto& entry : node) {
      const std::string key = entry.first.IsScalar() ? entry.first.Scalar() : std::string("(a complex key)");
      const int line = entry.first.Mark().line + 1;
      const auto [it, inserted] = first_line.emplace(key, line);
      if (!inserted) {
        return YamlTextProblem{line, join(path, key),
                               "duplicate key (first given at line " + std::to_string(it->second) + ")"};
      }
      if (auto p = duplicateIn(entry.second, join(path, key))) return p;
    }
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      if (auto p = duplicateIn(node[i], path + "[" + std::to_string(i) + "]")) return p;
    }
  }
  return std::nullopt;
}

}  // namespace

std::optional<YamlTextProblem> findDuplicateKey(const YAML::Node& root) {
  return duplicateIn(root, "");
}

}  // namespace linenav::core
