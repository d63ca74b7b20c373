#pragma once
// Small helpers shared by the synth tests.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "core/error.h"
#include "core/io.h"
#include "exec/task_spec.h"

namespace mcv::synth::testing {

// The balance task with small sample counts that the synthesis tests share, loaded once per process.
inline constexpr const char* kQuickTask = "tests/synth/data/balance_quick.yaml";
inline const exec::TaskSpec& quick_task() {
  static const exec::TaskSpec t = exec::load_task_spec(kQuickTask);
  return t;
}
inline const std::string& quick_task_text() {
  static const std::string t = read_text_file(kQuickTask);
  return t;
}

// A fresh folder under the system temp dir, removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            ("mcv_synth_" + std::to_string(::getpid()) + "_" + info->test_suite_name() + "_" + info->name());
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  std::string str() const { return path_.string(); }

 private:
  std::filesystem::path path_;
};

// Runs `f`, expects exception E whose message contains every fragment; returns the message.
template <typename E, typename F>
std::string expect_throw_containing(F&& f, std::initializer_list<std::string> fragments) {
  try {
    f();
  } catch (const E& e) {
    const std::string msg = e.what();
    for (const std::string& frag : fragments) EXPECT_NE(msg.find(frag), std::string::npos) << "message: " << msg;
    return msg;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "unexpected exception type: " << e.what();
    return "";
  }
  ADD_FAILURE() << "expected an exception";
  return "";
}

}  // namespace mcv::synth::testing
