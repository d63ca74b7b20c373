#include "core/output_folder.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>

#include "core/error.h"
#include "core/io.h"

namespace mcv {

namespace fs = std::filesystem;

namespace {

// Blocks SIGINT and SIGTERM in this thread for its lifetime: a signal then arrives after the commit, so a second
// Ctrl-C cannot end the process between two renames.
class SignalsBlocked {
 public:
  SignalsBlocked() {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set, &old_);
  }
  ~SignalsBlocked() { pthread_sigmask(SIG_SETMASK, &old_, nullptr); }
  SignalsBlocked(const SignalsBlocked&) = delete;
  SignalsBlocked& operator=(const SignalsBlocked&) = delete;

 private:
  sigset_t old_;
};

}  // namespace

OutputFolder::OutputFolder(std::string dir, std::vector<std::string> outputs)
    : dir_(std::move(dir)), outputs_(std::move(outputs)) {
  std::error_code ec;
  created_dir_ = !fs::exists(dir_, ec);
  make_directories(dir_);
  staging_ = (fs::path(dir_) / (".mcverify-staging-" + std::to_string(::getpid()))).string();
  fs::remove_all(staging_, ec);  // a leftover of an earlier process with this pid
  make_directories(staging_);
}

OutputFolder::~OutputFolder() {
  std::error_code ec;
  fs::remove_all(staging_, ec);
  if (!committed_ && created_dir_ && fs::is_empty(dir_, ec)) fs::remove(dir_, ec);
}

std::string OutputFolder::staged(const std::string& name) const { return (fs::path(staging_) / name).string(); }

void OutputFolder::commit(const std::vector<std::string>& written) {
  const SignalsBlocked blocked;
  for (const std::string& name : written) {
    std::error_code ec;
    fs::rename(staged(name), fs::path(dir_) / name, ec);
    if (ec) throw InputError((fs::path(dir_) / name).string() + ": cannot move the written file into place (" +
                             ec.message() + ")");
  }
  for (const std::string& name : outputs_) {
    if (std::find(written.begin(), written.end(), name) != written.end()) continue;
    std::error_code ec;
    fs::remove(fs::path(dir_) / name, ec);
  }
  committed_ = true;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

}  // namespace mcv
