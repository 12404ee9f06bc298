// SPDX-License-Identifier: MIT
#include "linenav/tools/common/cli.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <iostream>
#include <sstream>

#include "linenav/tools/common/version.hpp"

namespace linenav::tools {

namespace {

// Named subcommands of `app` that --help lists (option groups are unnamed subcommands).
std::vector<const CLI::App*> commandsOf(const CLI::App& app) {
  std::vector<const CLI::App*> out;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App* s) { return !s->get_name().empty(); })) {
    if (!sub->get_group().empty()) out.push_back(sub);
  }
  return out;
}

std::vector<const CLI::Option*> visibleOptions(const CLI::App& app, bool with_help) {
  std::vector<const CLI::Option*> out;
  for (const CLI::Option* opt : app.get_options([](const CLI::Option* o) { return !o->get_group().empty(); })) {
    if (!with_help && opt == app.get_help_ptr()) continue;
    out.push_back(opt);
  }
  return out;
}

// Every spelling of an option: "-c", "--config".
std::vector<std::string> spellings(const CLI::Option& opt) {
  std::vector<std::string> out;
  for (const std::string& s : opt.get_snames()) out.push_back("-" + s);
  for (const std::string& l : opt.get_lnames()) out.push_back("--" + l);
  return out;
}

std::vector<std::pair<std::string, std::string>> tabLines(const std::string& text) {
  std::vector<std::pair<std::string, std::string>> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const std::size_t tab = line.find('\t');
    out.emplace_back(line.substr(0, tab), tab == std::string::npos ? std::string() : line.substr(tab + 1));
  }
  return out;
}

std::string footerText(const ToolDoc& doc) {
  std::string out = "Exit status:\n";
  for (const auto& [code, meaning] : tabLines(doc.exit_status)) out += "  " + code + "  " + meaning + "\n";
  out += "See man " + doc.name + " for every command.";
  return out;
}

void setFooters(CLI::App& app, const std::string& footer) {
  app.footer(footer);
  for (CLI::App* sub : app.get_subcommands([](CLI::App* s) { return !s->get_name().empty(); }))
    setFooters(*sub, footer);
}

void writeFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) {
    std::cerr << path << ": cannot write\n";
    throw CLI::RuntimeError(kExitFailure);
  }
}

// Optimal string alignment distance: insertions, deletions, substitutions and swaps of two
// neighbouring letters each cost 1 ("biuld" is 1 from "build").
std::size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[a.size()][b.size()];
}

std::string quotedList(const std::vector<std::string>& names, const char* last_joiner) {
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i > 0) out += i + 1 == names.size() ? last_joiner : ", ";
    out += "'" + names[i] + "'";
  }
  return out;
}

std::string commandPath(const std::vector<CLI::App*>& chain, std::size_t last) {
  std::string out;
  for (std::size_t i = 0; i <= last; ++i) out += (i == 0 ? "" : " ") + chain[i]->get_name();
  return out;
}

// The message for a command line CLI11 refused, naming the word at fault: an unknown
// command or option at the level where it appeared, with the closest names.
void reportUsageError(CLI::App& app, const CLI::ParseError& error) {
  std::vector<CLI::App*> chain{&app};
  while (!chain.back()->get_subcommands().empty()) chain.push_back(chain.back()->get_subcommands().front());
  for (std::size_t level = chain.size(); level-- > 0;) {
    const CLI::App& at = *chain[level];
    const std::vector<std::string> words = at.remaining(false);
    if (words.empty()) continue;
    const std::string& word = words.front();
    const std::string where = commandPath(chain, level);
    if (word.size() > 1 && word[0] == '-') {
      const std::string name = word.substr(0, word.find('='));
      std::vector<std::string> names;
      for (const CLI::Option* opt : visibleOptions(at, true)) {
        for (const std::string& s : spellings(*opt)) names.push_back(s);
      }
      const std::vector<std::string> close = closestNames(name, names);
      std::cerr << where << ": unknown option '" << name << "'";
      if (!close.empty()) std::cerr << "; did you mean " << quotedList(close, " or ") << "?";
      std::cerr << "\nRun '" << where << " --help' for its options.\n";
      return;
    }
    const std::vector<const CLI::App*> commands = commandsOf(at);
    if (level + 1 == chain.size() && !commands.empty()) {
      std::vector<std::string> names;
      for (const CLI::App* c : commands) {
        names.push_back(c->get_name());
        for (const std::string& alias : c->get_aliases()) names.push_back(alias);
      }
      const std::vector<std::string> close = closestNames(word, names);
      std::cerr << where << ": unknown command '" << word << "'";
      if (!close.empty()) {
        std::cerr << "; did you mean " << quotedList(close, " or ") << "?";
      } else {
        std::vector<std::string> all;
        for (const CLI::App* c : commands) all.push_back(c->get_name());
        std::cerr << "; the commands are " << quotedList(all, " and ");
      }
      std::cerr << "\nRun '" << where << " --help' for the list of commands.\n";
      return;
    }
  }
  const std::size_t last = chain.size() - 1;
  const std::string where = commandPath(chain, last);
  const std::vector<const CLI::App*> commands = commandsOf(*chain[last]);
  if (dynamic_cast<const CLI::RequiredError*>(&error) != nullptr && !commands.empty() &&
      chain[last]->get_require_subcommand_min() > 0) {
    std::vector<std::string> all;
    for (const CLI::App* c : commands) all.push_back(c->get_name());
    std::cerr << where << ": a command is required: " << quotedList(all, " or ") << "\n";
  } else {
    // CLI11's own text, which may start with the subcommand's name: keep the full path.
    std::string what = error.what();
    const std::string own = chain[last]->get_name() + ": ";
    if (what.rfind(own, 0) == 0) what.erase(0, own.size());
    std::cerr << where << ": " << what << "\n";
  }
  std::cerr << "Run '" << where << " --help' for the usage.\n";
}

// roff: backslashes and minus signs escaped, a leading '.' or '\'' made literal.
std::string roff(const std::string& text) {
  std::string out;
  bool line_start = true;
  for (const char c : text) {
    if (line_start && (c == '.' || c == '\'')) out += "\\&";
    line_start = c == '\n';
    if (c == '\\') {
      out += "\\e";
    } else if (c == '-') {
      out += "\\-";
    } else {
      out += c;
    }
  }
  return out;
}

std::string upper(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  return s;
}

std::string synopsis(const CLI::App& app) {
  std::string out;
  if (!visibleOptions(app, false).empty()) out += " [OPTIONS]";
  for (const CLI::Option* opt : visibleOptions(app, false)) {
    if (!opt->get_positional()) continue;
    const std::string name = opt->get_name(true);
    out += opt->get_required() ? " " + name : " [" + name + "]";
  }
  if (!commandsOf(app).empty()) out += " COMMAND ...";
  return out;
}

void manOptions(std::ostringstream& out, const CLI::App& app, bool with_help) {
  for (const CLI::Option* opt : visibleOptions(app, with_help)) {
    std::string accepts;
    out << ".TP\n";
    if (opt->get_positional()) {
      out << "\\fI" << roff(opt->get_name(true)) << "\\fR";
    } else {
      const std::vector<std::string> names = spellings(*opt);
      for (std::size_t i = 0; i < names.size(); ++i) out << (i ? ", " : "") << "\\fB" << roff(names[i]) << "\\fR";
      if (opt->get_expected_max() != 0) {  // a flag expects no value
        // "FLOAT:FLOAT in [1 - 60]": the type, then what its check accepts.
        const std::string type = opt->get_type_name();
        const std::size_t colon = type.find(':');
        const std::string base = type.substr(0, colon);
        out << " \\fI" << roff(opt->get_expected_min() == 0 ? "[" + base + "]" : base) << "\\fR";
        if (colon != std::string::npos) accepts = type.substr(colon + 1);
      }
    }
    out << "\n" << roff(opt->get_description());
    if (!accepts.empty()) out << " (" << roff(accepts) << ")";
    if (opt->get_required()) out << " (required)";
    if (!opt->get_default_str().empty()) out << " (default: " << roff(opt->get_default_str()) << ")";
    out << "\n";
  }
}

void manCommands(std::ostringstream& out, const CLI::App& app, const std::string& prefix) {
  for (const CLI::App* sub : commandsOf(app)) {
    const std::string path = prefix + " " + sub->get_name();
    out << ".SS \"" << roff(path + synopsis(*sub)) << "\"\n" << roff(sub->get_description()) << "\n";
    if (!sub->get_aliases().empty()) {
      out << ".br\nAlso spelled:";
      for (const std::string& alias : sub->get_aliases()) out << " \\fB" << roff(alias) << "\\fR";
      out << "\n";
    }
    const std::vector<const CLI::App*> children = commandsOf(*sub);
    if (!children.empty()) {
      out << ".br\nCommands:";
      for (std::size_t i = 0; i < children.size(); ++i) {
        out << (i ? "," : "") << " \\fB" << roff(children[i]->get_name()) << "\\fR";
      }
      out << ".\n";
    }
    manOptions(out, *sub, false);
    manCommands(out, *sub, path);
  }
}

struct CompletionNode {
  std::string path;
  std::vector<std::string> commands;
  std::vector<std::string> options;
  std::vector<std::string> valued;  // options that take a value
};

void collect(const CLI::App& app, const std::string& path, std::vector<CompletionNode>& out) {
  CompletionNode node;
  node.path = path;
  for (const CLI::App* sub : commandsOf(app)) {
    node.commands.push_back(sub->get_name());
    for (const std::string& alias : sub->get_aliases()) node.commands.push_back(alias);
  }
  for (const CLI::Option* opt : visibleOptions(app, true)) {
    if (opt->get_positional()) continue;
    for (const std::string& s : spellings(*opt)) {
      node.options.push_back(s);
      if (opt->get_expected_min() > 0) node.valued.push_back(s);
    }
  }
  out.push_back(node);
  for (const CLI::App* sub : commandsOf(app))
    collect(*sub, path.empty() ? sub->get_name() : path + " " + sub->get_name(), out);
}

std::string joined(const std::vector<std::string>& words) {
  std::string out;
  for (const std::string& w : words) out += (out.empty() ? "" : " ") + w;
  return out;
}

}  // namespace

std::string standardExitStatus(bool opens_devices) {
  std::string out =
      "0\tdone\n"
      "1\tthe command ran and did not succeed (a run that did not complete, a file that could not be read or "
      "written, a request refused)\n"
      "2\tunknown command or option, bad value, or invalid configuration: nothing was done\n";
  if (opens_devices) out += "3\ta camera or robot could not be opened, or stopped answering\n";
  return out;
}

std::vector<std::string> closestNames(const std::string& word, const std::vector<std::string>& candidates) {
  const std::string bare = word.substr(std::min(word.find_first_not_of('-'), word.size()));
  const std::size_t limit = bare.size() <= 4 ? 1 : 2;
  std::size_t best = limit + 1;
  std::vector<std::string> out;
  for (const std::string& c : candidates) {
    const std::size_t d = editDistance(word, c);
    if (d < best) {
      best = d;
      out.clear();
    }
    if (d == best && std::find(out.begin(), out.end(), c) == out.end()) out.push_back(c);
  }
  if (out.empty() && bare.size() >= 2) {
    for (const std::string& c : candidates) {
      if (c.rfind(word, 0) == 0) out.push_back(c);
    }
    if (out.size() != 1) out.clear();
  }
  return out;
}

void finishCommandLine(CLI::App& app, const ToolDoc& doc) {
  app.name(doc.name);
  app.set_version_flag("--version", version::line(doc.name), "Print the version and the git commit, and exit");
  // Hidden (empty group): the build writes the man page and the completion with these.
  app.add_option_function<std::string>(
         "--generate-man",
         [&app, doc](const std::string& file) {
           writeFile(file, manPage(app, doc));
           throw CLI::Success();
         },
         "write the man page to FILE")
      ->group("")
      ->trigger_on_parse();
  app.add_option_function<std::string>(
         "--generate-bash-completion",
         [&app, doc](const std::string& file) {
           writeFile(file, bashCompletion(app, doc.name));
           throw CLI::Success();
         },
         "write the bash completion script to FILE")
      ->group("")
      ->trigger_on_parse();
  setFooters(app, footerText(doc));
}

std::optional<int> parseCommandLine(CLI::App& app, int argc, const char* const* argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {
    // A command's exitWith(code): it printed its own message.
    return e.get_exit_code();
  } catch (const CLI::Success& e) {
    // --help, --version, a generator.
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    reportUsageError(app, e);
    return kExitUsage;
  }
  return std::nullopt;
}

std::string manPage(const CLI::App& app, const ToolDoc& doc) {
  std::ostringstream out;
  out << ".\\\" Generated from the command tree of " << doc.name << " " << version::kProject << " (" << doc.name
      << " --generate-man); do not edit.\n";
  out << ".TH \"" << upper(doc.name) << "\" \"" << doc.man_section << "\" \"\" \"linenav " << version::kProject
      << "\" \"linenav manual\"\n";
  out << ".SH NAME\n" << roff(doc.name) << " \\- " << roff(doc.summary) << "\n";
  out << ".SH SYNOPSIS\n.B " << roff(doc.name) << "\n" << roff(synopsis(app).substr(1)) << "\n";
  out << ".SH DESCRIPTION\n";
  if (doc.description.empty()) out << roff(app.get_description()) << "\n";
  std::istringstream paragraphs(doc.description);
  std::string line;
  bool new_paragraph = true;
  while (std::getline(paragraphs, line)) {
    if (line.empty()) {
      new_paragraph = true;
      continue;
    }
    if (new_paragraph) out << ".PP\n";
    new_paragraph = false;
    out << roff(line) << "\n";
  }
  out << ".SH OPTIONS\n";
  manOptions(out, app, true);
  if (!commandsOf(app).empty()) {
    out << ".SH COMMANDS\nEach command takes \\fB\\-h\\fR, \\fB\\-\\-help\\fR for its own usage.\n";
    manCommands(out, app, doc.name);
  }
  out << ".SH \"EXIT STATUS\"\n";
  for (const auto& [code, meaning] : tabLines(doc.exit_status))
    out << ".TP\n.B " << roff(code) << "\n" << roff(meaning) << "\n";
  if (!doc.files.empty()) {
    out << ".SH FILES\n";
    for (const auto& [path, what] : tabLines(doc.files)) out << ".TP\n.I " << roff(path) << "\n" << roff(what) << "\n";
  }
  if (!doc.see_also.empty()) out << ".SH \"SEE ALSO\"\n" << roff(doc.see_also) << "\n";
  return out.str();
}

std::string bashCompletion(const CLI::App& app, const std::string& tool) {
  std::vector<CompletionNode> nodes;
  collect(app, "", nodes);
  std::string fn = "_" + tool;
  std::replace_if(
      fn.begin(), fn.end(), [](char c) { return !std::isalnum(static_cast<unsigned char>(c)); }, '_');
  std::ostringstream out;
  out << "# bash completion for " << tool << " " << version::kProject << ", generated from its command tree (" << tool
      << " --generate-bash-completion); do not edit.\n";
  auto table = [&](const char* name, auto member) {
    out << fn << "_" << name << "() {\n  case \"$1\" in\n";
    for (const CompletionNode& n : nodes) {
      const std::vector<std::string>& words = n.*member;
      if (!words.empty()) out << "    \"" << n.path << "\") echo \"" << joined(words) << "\" ;;\n";
    }
    out << "  esac\n}\n";
  };
  table("commands", &CompletionNode::commands);
  table("options", &CompletionNode::options);
  table("valued", &CompletionNode::valued);
  // Walks the words before the cursor: a word naming a command of the path so far extends
  // it; an option that takes a value skips its value. Then offers the path's options (for a
  // word starting with '-'), its commands, or file names (option values, positionals).
  out << fn << "() {\n"
      << "  local cur=${COMP_WORDS[COMP_CWORD]} path=\"\" i w skip=0\n"
      << "  for ((i = 1; i < COMP_CWORD; i++)); do\n"
      << "    w=${COMP_WORDS[i]}\n"
      << "    if ((skip)); then skip=0; continue; fi\n"
      << "    if [[ $w == -* ]]; then\n"
      << "      [[ $w != *=* && \" $(" << fn << "_valued \"$path\") \" == *\" $w \"* ]] && skip=1\n"
      << "      continue\n"
      << "    fi\n"
      << "    [[ \" $(" << fn << "_commands \"$path\") \" == *\" $w \"* ]] && path=${path:+$path }$w\n"
      << "  done\n"
      << "  if ((skip)); then\n"
      << "    compopt -o filenames 2>/dev/null; COMPREPLY=($(compgen -f -- \"$cur\")); return 0\n"
      << "  fi\n"
      << "  if [[ $cur == -* ]]; then\n"
      << "    COMPREPLY=($(compgen -W \"$(" << fn << "_options \"$path\")\" -- \"$cur\")); return 0\n"
      << "  fi\n"
      << "  local commands=$(" << fn << "_commands \"$path\")\n"
      << "  if [[ -n $commands ]]; then\n"
      << "    COMPREPLY=($(compgen -W \"$commands\" -- \"$cur\"))\n"
      << "  else\n"
      << "    compopt -o filenames 2>/dev/null; COMPREPLY=($(compgen -f -- \"$cur\"))\n"
      << "  fi\n"
      << "  return 0\n"
      << "}\n"
      << "complete -F " << fn << " " << tool << "\n";
  return out.str();
}

}  // namespace linenav::tools
