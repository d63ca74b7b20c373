#pragma once
// Runs the built mcverify executable (path from the MCVERIFY_BIN compile definition) with stdout and stderr
// captured, in a per-process scratch folder that is removed after the last test.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "core/io.h"

namespace mcv::cli_test {

struct CliRun {
  int code = -1;
  std::string out, err;
};

inline std::filesystem::path temp_dir() {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("mcv_cli_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

class ScratchCleanup : public ::testing::Environment {
 public:
  void TearDown() override { std::filesystem::remove_all(temp_dir()); }
};
inline const auto* const kCleanup = ::testing::AddGlobalTestEnvironment(new ScratchCleanup);

// Runs `mcverify <args>` through the shell from the working directory (ctest runs tests at the repo root).
inline CliRun run(const std::string& args) {
  const auto out = temp_dir() / "stdout.txt", err = temp_dir() / "stderr.txt";
  const std::string cmd = std::string(MCVERIFY_BIN) + " " + args + " >" + out.string() + " 2>" + err.string();
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_text_file(out.string());
  r.err = read_text_file(err.string());
  return r;
}

// Writes `text` to the scratch folder and returns its path.
inline std::string write_case(const std::string& name, const std::string& text) {
  const auto p = temp_dir() / name;
  write_file_atomic(p.string(), text);
  return p.string();
}

}  // namespace mcv::cli_test
