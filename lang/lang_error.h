#pragma once
// The one error type of the design language.
//
// Every problem found while lexing, parsing, checking or evaluating a design block is a LangError: it names the
// step (the design block, e.g. "task_converter"), the 1-based line and column in that block, what was expected
// and what was found, plus an optional hint ("did you mean ...?"). The formatted message is what goes back to the
// designer in a reflection turn, e.g.
//   step "task_converter", line 3, column 9: expected a defined name, found "pole_angel"; did you mean "pole_angle"?

#include <string>

#include "core/error.h"

namespace mcv::lang {

class LangError : public InputError {
 public:
  LangError(std::string step, int line, int column, std::string expected, std::string found, std::string hint = "")
      : InputError(format(step, line, column, expected, found, hint)),
        step_(std::move(step)),
        line_(line),
        column_(column),
        expected_(std::move(expected)),
        found_(std::move(found)),
        hint_(std::move(hint)) {}

  const std::string& step() const { return step_; }
  int line() const { return line_; }
  int column() const { return column_; }
  const std::string& expected() const { return expected_; }
  const std::string& found() const { return found_; }
  const std::string& hint() const { return hint_; }
  // "expected E, found F[; hint]" without the location prefix.
  std::string detail() const { return detail(expected_, found_, hint_); }

  static std::string detail(const std::string& expected, const std::string& found, const std::string& hint) {
    std::string s = "expected " + expected + ", found " + found;
    if (!hint.empty()) s += "; " + hint;
    return s;
  }
  static std::string format(const std::string& step, int line, int column, const std::string& expected,
                            const std::string& found, const std::string& hint) {
    return "step \"" + step + "\", line " + std::to_string(line) + ", column " + std::to_string(column) + ": " +
           detail(expected, found, hint);
  }

 private:
  std::string step_;
  int line_;
  int column_;
  std::string expected_;
  std::string found_;
  std::string hint_;
};

}  // namespace mcv::lang
