#pragma once
// Small text helpers the builtin designer's skill files share (builtin_designer.cpp, builtin_door.cpp,
// builtin_wipe.cpp, builtin_pick_place.cpp): writing an answer's blocks and numbers, reading numbers from the
// conversation's sentences.

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "core/format.h"

namespace mcv::synth::answer {

// A number as a design block writes it (nine significant digits).
inline std::string num(double x) { return format_number(x, 9); }

// One answer step: its tag, then its fenced code.
inline std::string block(const std::string& step, const std::string& code) {
  return "<" + step + ">\n```python\n" + code + "```\n";
}

// "[a, b, c]" with num().
inline std::string list(const Eigen::VectorXd& v) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? ", " : "") + num(v[i]);
  return s + "]";
}

// The number `s` states, NaN when it states none.
inline double number(const std::string& s) {
  try {
    return std::stod(s);
  } catch (const std::exception&) {
    return std::nan("");
  }
}

// The numbers of "a, b, c" (commas or spaces between them); empty when one of them is not a number.
inline Eigen::VectorXd numbers(const std::string& text) {
  std::string cleaned = text;
  std::replace(cleaned.begin(), cleaned.end(), ',', ' ');
  std::istringstream in(cleaned);
  std::vector<double> v;
  for (std::string tok; in >> tok;) {
    try {
      v.push_back(std::stod(tok));
    } catch (const std::exception&) {
      return Eigen::VectorXd();
    }
  }
  return Eigen::Map<Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

}  // namespace mcv::synth::answer
