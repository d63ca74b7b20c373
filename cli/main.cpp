// The mcverify executable: a CLI11 app whose subcommands register themselves (cli/command.h).

#include <algorithm>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cli/command.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/version.h"

int main(int argc, char** argv) {
  using mcv::ExitCode;
  mcv::install_interrupt_handlers();  // SIGINT / SIGTERM: stop at the next safe point, exit 130
  CLI::App app{"mcverify: certified hierarchical controllers for robot skills"};
  app.footer(mcv::cli::kExitCodesHelp);
  app.set_version_flag("--version", std::string("mcverify ") + mcv::kVersion);
  app.require_subcommand(1);

  std::vector<mcv::cli::Command> cmds = mcv::cli::commands();
  std::sort(cmds.begin(), cmds.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  std::vector<std::pair<CLI::App*, mcv::cli::RunFn>> subs;
  for (const auto& c : cmds) {
    CLI::App* sub = app.add_subcommand(c.name, c.description);
    sub->footer(mcv::cli::kExitCodesHelp);
    subs.emplace_back(sub, c.setup(*sub));
  }

  if (const std::string unknown = mcv::cli::unknown_argument(app, std::vector<std::string>(argv + 1, argv + argc));
      !unknown.empty()) {
    std::cerr << unknown << "\nRun with --help for more information.\n";
    return static_cast<int>(ExitCode::kBadInput);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    // CLI11 returns 0 for --help/--version; any real parse error is bad input.
    return rc == 0 ? 0 : static_cast<int>(ExitCode::kBadInput);
  }

  for (auto& [sub, run] : subs) {
    if (!sub->parsed()) continue;
    try {
      return run();
    } catch (const mcv::Interrupted& e) {
      std::cerr << "mcverify " << sub->get_name() << ": " << e.what() << "\n";
      return e.code();
    } catch (const mcv::Error& e) {
      std::cerr << "mcverify " << sub->get_name() << ": error: " << e.what() << "\n";
      return static_cast<int>(e.code());
    } catch (const std::exception& e) {
      std::cerr << "mcverify " << sub->get_name() << ": internal error: " << e.what() << "\n";
      return static_cast<int>(ExitCode::kNumerical);
    }
  }
  return static_cast<int>(ExitCode::kBadInput);
}
