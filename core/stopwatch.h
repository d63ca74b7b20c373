#pragma once
// Wall-clock seconds since construction (steady clock), for the "seconds" of obligations and reports.

#include <chrono>

namespace mcv {

class Stopwatch {
 public:
  double seconds() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace mcv
