#pragma once
// Runs the built mcverify executable (path from the MCVERIFY_BIN compile definition) with stdout and stderr
// captured, in a per-process scratch folder that is removed after the last test.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <thread>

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

// Runs `mcverify <args>` through the shell from the working directory (ctest runs tests at the repo root);
// `launcher` goes before the executable (environment assignments, `mpirun -np 2`).
inline CliRun run(const std::string& args, const std::string& launcher = "") {
  const auto out = temp_dir() / "stdout.txt", err = temp_dir() / "stderr.txt";
  const std::string cmd = (launcher.empty() ? "" : launcher + " ") + std::string(MCVERIFY_BIN) + " " + args + " >" +
                          out.string() + " 2>" + err.string();
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_text_file(out.string());
  r.err = read_text_file(err.string());
  return r;
}

// A running `mcverify <args>` (its own process, not a shell's: the shell execs it), for signal tests.
struct Child {
  pid_t pid = -1;
  std::filesystem::path out, err;
};

inline Child spawn(const std::string& args, const std::string& tag) {
  Child c;
  c.out = temp_dir() / (tag + ".stdout.txt");
  c.err = temp_dir() / (tag + ".stderr.txt");
  const std::string cmd =
      "exec " + std::string(MCVERIFY_BIN) + " " + args + " >" + c.out.string() + " 2>" + c.err.string();
  c.pid = ::fork();
  if (c.pid == 0) {
    ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  return c;
}

// Waits for the child; code -1 when it did not exit normally (killed by a signal).
inline CliRun wait_for(const Child& c) {
  int status = 0;
  ::waitpid(c.pid, &status, 0);
  CliRun r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_text_file(c.out.string());
  r.err = read_text_file(c.err.string());
  return r;
}

// Polls `ready` (every 5 ms) until it holds or the child has exited; true when it holds. A synchronisation with
// the child's progress, not a timing assertion: the bound only keeps a broken build from hanging the test.
inline bool wait_until(const Child& c, const std::function<bool()>& ready,
                       std::chrono::seconds bound = std::chrono::seconds(120)) {
  const auto end = std::chrono::steady_clock::now() + bound;
  while (std::chrono::steady_clock::now() < end) {
    if (ready()) return true;
    siginfo_t info{};
    if (::waitid(P_PID, static_cast<id_t>(c.pid), &info, WEXITED | WNOHANG | WNOWAIT) == 0 && info.si_pid == c.pid)
      return false;  // exited (not reaped: wait_for still gets its status)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

// True once the process catches `sig` (its handler is installed): the SigCgt mask of /proc/PID/status.
inline bool catches(pid_t pid, int sig) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("SigCgt:", 0) != 0) continue;
    const unsigned long long mask = std::stoull(line.substr(7), nullptr, 16);
    return (mask >> (sig - 1)) & 1ull;
  }
  return false;
}

// Writes `text` to the scratch folder and returns its path.
inline std::string write_case(const std::string& name, const std::string& text) {
  const auto p = temp_dir() / name;
  write_file_atomic(p.string(), text);
  return p.string();
}

// The balance design of tests/synth/data on the quick balance task (small sample counts), and its genuine
// certificate (`mcverify verify`), written once per test process.
inline constexpr const char* kQuickTask = "tests/synth/data/balance_quick.yaml";
inline constexpr const char* kBalanceDesign = "tests/synth/data/balance_design.py";
inline const std::string& balance_certificate() {
  static const std::string path = [] {
    const std::string p = (temp_dir() / "certificate.json").string();
    const CliRun r = run(std::string("verify --design ") + kBalanceDesign + " --task " + kQuickTask +
                         " --threads 2 --output " + p);
    EXPECT_EQ(r.code, 0) << r.out << r.err;
    return p;
  }();
  return path;
}

}  // namespace mcv::cli_test
