#include "cli/command.h"

#include <algorithm>
#include <cctype>
#include <iostream>

#include "core/suggest.h"

namespace mcv::cli {

namespace {
std::vector<Command>& registry() {
  static std::vector<Command> r;
  return r;
}
}  // namespace

int register_command(const std::string& name, const std::string& description, SetupFn setup) {
  registry().push_back(Command{name, description, std::move(setup)});
  return static_cast<int>(registry().size());
}

const std::vector<Command>& commands() { return registry(); }

const char* const kExitCodesHelp =
    "Exit codes: 0 success (solved, certified, successful); 1 refuted or failed check; 2 bad input;\n"
    "            3 numerical failure or inconclusive; 4 LLM/service failure;\n"
    "            130 interrupted by SIGINT or SIGTERM (stopped at the next safe point; no output of the run is\n"
    "            written, previous outputs stay; a second signal ends the process at once).";

namespace {

// "--name" or "-n" (with an optional "=value"): the shape of an option, never of a number such as "-0.5".
bool looks_like_option(const std::string& a) {
  if (a.size() >= 3 && a.compare(0, 2, "--") == 0) return std::isalpha(static_cast<unsigned char>(a[2])) != 0;
  return a.size() == 2 && a[0] == '-' && std::isalpha(static_cast<unsigned char>(a[1])) != 0;
}

std::vector<std::string> option_names(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::Option* o : app.get_options()) {
    for (const std::string& n : o->get_lnames()) names.push_back("--" + n);
    for (const std::string& n : o->get_snames()) names.push_back("-" + n);
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::vector<std::string> subcommand_names(CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::App* s : app.get_subcommands([](CLI::App*) { return true; })) names.push_back(s->get_name());
  return names;
}

std::string unknown(const std::string& what, const std::string& name, const std::vector<std::string>& known,
                    const std::string& list_name) {
  const std::string hint = did_you_mean(name, known);
  return "unknown " + what + " \"" + name + "\"" + (hint.empty() ? "" : "; " + hint) + " (" + list_name + ": " +
         join_names(known) + ")";
}

}  // namespace

std::string unknown_argument(CLI::App& app, const std::vector<std::string>& args) {
  CLI::App* current = &app;
  std::string path = "mcverify";
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--") break;
    if (looks_like_option(a)) {
      const std::string name = a.substr(0, a.find('='));
      const CLI::Option* o = current->get_option_no_throw(name);
      if (!o) return path + ": error: " + unknown("option", name, option_names(*current), "options");
      if (o->get_items_expected_max() > 0 && name.size() == a.size()) ++i;  // its value follows
      continue;
    }
    const std::vector<std::string> subs = subcommand_names(*current);
    if (std::find(subs.begin(), subs.end(), a) != subs.end()) {
      current = current->get_subcommand(a);
      path += " " + a;
    } else if (current == &app || !subs.empty()) {  // a command with subcommands takes no positional values
      return path + ": error: " + unknown("subcommand", a, subs, "subcommands");
    }
  }
  return "";
}

void emit_json(const Json& j, const std::string& output_path) {
  const std::string text = j.dump(2) + "\n";
  if (output_path.empty()) {
    std::cout << text << std::flush;
  } else {
    write_file_atomic(output_path, text);
  }
}

}  // namespace mcv::cli
