// The interruption flag and the output folder that never holds a mix of two runs' files.

#include "core/interrupt.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <map>
#include <thread>

#include "core/io.h"
#include "core/output_folder.h"

namespace mcv {
namespace {

namespace fs = std::filesystem;

TEST(Interrupt, SignalSetsTheFlagAndTheSafePointThrows) {
  install_interrupt_handlers();
  EXPECT_NO_THROW(check_interrupted("nothing"));
  ASSERT_EQ(std::raise(SIGTERM), 0);  // the handler runs before raise returns; the process lives on
  EXPECT_TRUE(interrupt_requested());
  EXPECT_EQ(interrupt_signal(), SIGTERM);
  try {
    check_interrupted("the test's loop");
    FAIL() << "expected Interrupted";
  } catch (const Interrupted& e) {
    EXPECT_STREQ(e.what(), "interrupted by SIGTERM during the test's loop");
    EXPECT_EQ(e.code(), 130);
  }
  clear_interrupt();
  EXPECT_FALSE(interrupt_requested());
  request_interrupt(SIGINT);
  EXPECT_EQ(interrupt_signal(), SIGINT);
  clear_interrupt();
}

// A scratch folder per test.
struct Scratch {
  fs::path dir = fs::temp_directory_path() / ("mcv_output_folder_test_" + std::to_string(::getpid()));
  Scratch() { fs::remove_all(dir); }
  ~Scratch() { fs::remove_all(dir); }
};

std::map<std::string, std::string> files_in(const fs::path& dir) {
  std::map<std::string, std::string> m;
  for (const auto& e : fs::directory_iterator(dir))
    m[e.path().filename().string()] = e.is_regular_file() ? read_text_file(e.path().string()) : "<folder>";
  return m;
}

TEST(OutputFolder, CommitReplacesTheWholeSet) {
  Scratch s;
  const fs::path out = s.dir / "out";
  {
    OutputFolder f(out.string(), {"a.txt", "b.txt", "c.txt"});
    write_file_atomic(f.staged("a.txt"), "a1");
    write_file_atomic(f.staged("b.txt"), "b1");
    EXPECT_EQ(files_in(out).size(), 1u) << "nothing but the staging folder before the commit";
    f.commit({"a.txt", "b.txt"});
  }
  EXPECT_EQ(files_in(out), (std::map<std::string, std::string>{{"a.txt", "a1"}, {"b.txt", "b1"}}));
  write_file_atomic((out / "notes.txt").string(), "the user's own file");
  {
    OutputFolder f(out.string(), {"a.txt", "b.txt", "c.txt"});
    write_file_atomic(f.staged("a.txt"), "a2");
    write_file_atomic(f.staged("c.txt"), "c2");
    f.commit({"a.txt", "c.txt"});
  }
  // b.txt was the previous run's and is not this run's: removed; files the command never writes stay.
  EXPECT_EQ(files_in(out), (std::map<std::string, std::string>{
                               {"a.txt", "a2"}, {"c.txt", "c2"}, {"notes.txt", "the user's own file"}}));
}

TEST(OutputFolder, WithoutCommitTheFolderStaysAsItWas) {
  Scratch s;
  const fs::path out = s.dir / "out";
  fs::create_directories(out);
  write_file_atomic((out / "a.txt").string(), "previous");
  {
    OutputFolder f(out.string(), {"a.txt", "b.txt"});
    write_file_atomic(f.staged("a.txt"), "half of a new run");
    write_file_atomic(f.staged("b.txt"), "new");
    EXPECT_TRUE(fs::exists(f.staging_dir()));
  }  // an error or an interruption unwinds here
  EXPECT_EQ(files_in(out), (std::map<std::string, std::string>{{"a.txt", "previous"}}));
  // A folder the run created is removed again when it stays empty.
  const fs::path fresh = s.dir / "fresh" / "nested";
  { OutputFolder f(fresh.string(), {"a.txt"}); }
  EXPECT_FALSE(fs::exists(fresh));
}

// Deadlines are per thread: a synthesis whose budget ran out on one thread (mcverify bench --jobs) does not stop
// another's work; a worker inherits its parent's deadline explicitly.
TEST(Deadline, ExpiredOnOneThreadIsInvisibleToAnotherAndInheritedByWorkers) {
  const ScopedDeadline expired(1e-9);
  while (!deadline_passed()) std::this_thread::yield();
  EXPECT_TRUE(interrupt_requested());
  EXPECT_THROW(check_interrupted("a test"), BudgetExhausted);
  bool other_passed = true, worker_passed = false;
  const long long parent = current_deadline();
  std::thread other([&] { other_passed = deadline_passed() || interrupt_requested(); });
  std::thread worker([&] {
    const InheritedDeadline inherit(parent);
    worker_passed = deadline_passed();
  });
  other.join();
  worker.join();
  EXPECT_FALSE(other_passed);
  EXPECT_TRUE(worker_passed);
}

}  // namespace
}  // namespace mcv
