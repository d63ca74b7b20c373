#pragma once
// Shared pieces of the libFuzzer targets.
//
// The oracle of every target: the code under test may reject its input only with an mcv::Error (InputError for
// bad input, NumericalError where a computation legitimately fails). Any other exception escapes
// LLVMFuzzerTestOneInput, terminates the process and is reported by libFuzzer as a crash, as are sanitizer
// reports, timeouts (-timeout) and leaks (-detect_leaks).

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/error.h"

namespace mcv::fuzz {

inline std::string text_of(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

// A file of this process holding `text`, for readers that take a path (the product reads files, so the
// fuzzers do too). Rewritten for every input; removed at exit.
class InputFile {
 public:
  explicit InputFile(const char* suffix) {
    const char* dir = std::getenv("TMPDIR");
    path_ = std::string(dir && *dir ? dir : "/tmp") + "/mcv_fuzz_" + std::to_string(::getpid()) + suffix;
  }
  ~InputFile() { std::remove(path_.c_str()); }
  const std::string& write(const std::string& text) {
    std::FILE* f = std::fopen(path_.c_str(), "wb");
    if (!f) std::abort();
    if (!text.empty() && std::fwrite(text.data(), 1, text.size(), f) != text.size()) std::abort();
    std::fclose(f);
    return path_;
  }

 private:
  std::string path_;
};

}  // namespace mcv::fuzz
