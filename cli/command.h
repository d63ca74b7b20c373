#pragma once
// Subcommand registry of the mcverify executable. Each cli/cmd_<name>.cpp registers itself with
// MCV_REGISTER_COMMAND; main.cpp knows none of them by name.

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

#include "core/io.h"

namespace mcv::cli {

// Runs the chosen subcommand after parsing and returns its exit code (an mcv::ExitCode value).
using RunFn = std::function<int()>;
// Declares options on the subcommand and returns the function to run; captured option storage must outlive
// the call (keep it in a shared_ptr captured by the RunFn).
using SetupFn = std::function<RunFn(CLI::App& sub)>;

struct Command {
  std::string name;
  std::string description;
  SetupFn setup;
};

int register_command(const std::string& name, const std::string& description, SetupFn setup);
const std::vector<Command>& commands();

// The exit-code table shown in every --help.
extern const char* const kExitCodesHelp;

// The first name on the command line (argv without the program) that `app` does not know, as the error line to
// print, with the closest known name:
//   mcverify: error: unknown subcommand "verfy"; did you mean "verify"? (subcommands: check, invariance, ...)
//   mcverify riccati: error: unknown option "--inptu"; did you mean "--input"? (options: --help, --input, ...)
// "" when every subcommand and option name is known (CLI11 then reports anything else). Checked before parsing
// because CLI11 reports a missing required option before an unexpected one. Option values are skipped (a value
// such as "-0.5,0.1" is never taken for an option); nothing after "--" is checked.
std::string unknown_argument(CLI::App& app, const std::vector<std::string>& args);

// Writes JSON (2-space indent) to `output_path` atomically, or to stdout when output_path is empty.
void emit_json(const Json& j, const std::string& output_path);

}  // namespace mcv::cli

#define MCV_CONCAT_INNER(a, b) a##b
#define MCV_CONCAT(a, b) MCV_CONCAT_INNER(a, b)
#define MCV_REGISTER_COMMAND(name, description, setup) \
  static const int MCV_CONCAT(mcv_command_registered_, __LINE__) = ::mcv::cli::register_command(name, description, setup)
