// Inputs found by the libFuzzer targets (fuzz/) that once crashed core/: each must now be a clean InputError.

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "core/io.h"

namespace mcv {
namespace {

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = (std::filesystem::temp_directory_path() / name).string();
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

std::string input_error_of(const std::string& path) {
  try {
    read_json_file(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// fuzz_certificate: a number literal beyond double range made nlohmann throw out_of_range (406), which escaped
// read_json_file as an "internal error".
TEST(FuzzRegression, JsonNumberOverflowIsInputErrorWithPosition) {
  const std::string path = write_temp("mcv_fuzz_overflow.json", "{\"a\": [1,\n  2.3215171738131185e2820165]}");
  const std::string what = input_error_of(path);
  std::remove(path.c_str());
  EXPECT_NE(what.find("mcv_fuzz_overflow.json: line 2, column 3: field \"a[1]\": number 2.3215171738131185e2820165 "
                      "is out of the range of a double"),
            std::string::npos)
      << what;
}

TEST(FuzzRegression, JsonNegativeOverflowIsInputError) {
  const std::string path = write_temp("mcv_fuzz_overflow2.json", "{\"samples\": -1e400}");
  const std::string what = input_error_of(path);
  std::remove(path.c_str());
  EXPECT_NE(what.find("line 1, column 13: field \"samples\": number -1e400 is out of the range of a double"),
            std::string::npos)
      << what;
}

}  // namespace
}  // namespace mcv
