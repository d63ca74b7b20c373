#pragma once
// Compact number text for messages, prompts and reports.

#include <Eigen/Dense>
#include <cstdio>
#include <string>

namespace mcv {

// printf "%.<digits>g" (digits 1..17): 6 for messages, 17 for values that must read back exactly.
inline std::string format_number(double v, int digits = 6) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

// "[a, b, c]" with format_number.
inline std::string format_vector(const Eigen::Ref<const Eigen::VectorXd>& x, int digits = 6) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < x.size(); ++i) s += (i ? ", " : "") + format_number(x[i], digits);
  return s + "]";
}

}  // namespace mcv
