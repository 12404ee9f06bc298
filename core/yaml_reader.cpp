// SPDX-License-Identifier: MIT
// YamlReader: strict typed reading with errors that name file, line and key path.
#include "linenav/core/yaml_reader.hpp"

#include <fstream>
#include <sstream>

#include "linenav/core/yaml_scan.hpp"

namespace linenav::core {

Check<std::string> oneOf(std::vector<std::string> choices) {
  return [choices = std::move(choices)](const std::string& v) {
    for (const auto& c : choices) {
      if (v == c) return std::string();
    }
    std::string list;
    for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
    return "must be one of: " + list;
  };
}

Check<std::string> nonEmpty() {
  return [](const std::string& v) { return v.empty() ? std::string("must not be empty") : std::string(); };
}

YamlReader YamlReader::fromFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw ConfigError(path + ": cannot open file");
  }
  std::stringstream text;
  text << in.rdbuf();
  return fromString(text.str(), path);
}

YamlReader YamlReader::fromString(const std::string& text, const std::string& name) {
  const auto refuse = [&name](const YamlTextProblem& p) {
    throw ConfigError(name + ":" + std::to_string(p.line) + ": " + (p.key_path.empty() ? "" : p.key_path + ": ") +
                      p.what);
  };
  // Before parsing: yaml-cpp would read an unclosed quote to the next quote or the end.
  if (const auto open = findOpenQuote(text)) refuse(*open);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(name + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
  }
  if (root.IsNull()) {
    root = YAML::Node(YAML::NodeType::Map);
  }
  if (!root.IsMap()) {
    throw ConfigError(name + ": expected a mapping at the top level");
  }
  if (const auto duplicate = findDuplicateKey(root)) refuse(*duplicate);
  return YamlReader(root, name, "");
}

YamlReader::YamlReader(const YAML::Node& node, std::string file, std::string path)
    : node_(node), file_(std::move(file)), path_(std::move(path)) {}

std::string YamlReader::keyPath(const std::string& key) const {
  if (key.empty()) return path_;
  return path_.empty() ? key : path_ + "." + key;
}

std::string YamlReader::describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Map: return "(a mapping)";
    case YAML::NodeType::Sequence: return "(a list)";
    case YAML::NodeType::Null: return "(null)";
    default: return node.Scalar();
  }
}

void YamlReader::failAt(const YAML::Node& at, const std::string& key, const std::string& value,
                        const std::string& what) const {
  const auto mark = at.Mark();
  const std::string where = mark.line >= 0 ? file_ + ":" + std::to_string(mark.line + 1) : file_;
  throw ConfigError(where + ": " + keyPath(key) + " = " + value + ": " + what);
}

void YamlReader::fail(const std::string& key, const std::string& what) const {
  const YAML::Node at = key.empty() ? node_ : node_[key];
  const auto mark = (at && at.IsDefined()) ? at.Mark() : node_.Mark();
  const std::string where = mark.line >= 0 ? file_ + ":" + std::to_string(mark.line + 1) : file_;
  throw ConfigError(where + ": " + keyPath(key) + ": " + what);
}

YamlReader YamlReader::section(const std::string& key) {
  used_.insert(key);
  const YAML::Node child = node_[key];
  if (!child || child.IsNull()) {
    return YamlReader(YAML::Node(YAML::NodeType::Map), file_, keyPath(key));
  }
  if (!child.IsMap()) {
    failAt(child, key, describe(child), "expected a mapping");
  }
  return YamlReader(child, file_, keyPath(key));
}

std::vector<YamlReader> YamlReader::sequence(const std::string& key, bool required) {
  used_.insert(key);
  const YAML::Node child = node_[key];
  std::vector<YamlReader> out;
  if (!child || child.IsNull()) {
    if (required) fail(key, "missing required key");
    return out;
  }
  if (!child.IsSequence()) {
    failAt(child, key, describe(child), "expected a list");
  }
  for (std::size_t i = 0; i < child.size(); ++i) {
    const YAML::Node element = child[i];
    const std::string name = keyPath(key) + "[" + std::to_string(i) + "]";
    if (!element.IsMap()) {
      const auto mark = element.Mark();
      throw ConfigError(file_ + ":" + std::to_string(mark.line + 1) + ": " + name + ": expected a mapping");
    }
    out.emplace_back(element, file_, name);
  }
  return out;
}

void YamlReader::finish() const {
  for (const auto& entry : node_) {
    const std::string key = entry.first.as<std::string>();
    if (used_.count(key) == 0) {
      std::string known;
      for (const auto& k : used_) known += (known.empty() ? "" : ", ") + k;
      const auto mark = entry.first.Mark();
      throw ConfigError(file_ + ":" + std::to_string(mark.line + 1) + ": " + keyPath(key) +
                        ": unknown key (known here: " + known + ")");
    }
  }
}

}  // namespace linenav::core
