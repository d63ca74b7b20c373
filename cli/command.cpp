#include "cli/command.h"

#include <iostream>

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

void emit_json(const Json& j, const std::string& output_path) {
  const std::string text = j.dump(2) + "\n";
  if (output_path.empty()) {
    std::cout << text << std::flush;
  } else {
    write_file_atomic(output_path, text);
  }
}

}  // namespace mcv::cli
