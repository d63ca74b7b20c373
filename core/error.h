#pragma once
// Errors and exit codes shared by every module.
//
// Two channels (STYLE.md): bad arguments and bad input throw one of the exceptions below, with a message that
// names the file, field or argument and what was expected; numerical outcomes are values with a status.

#include <stdexcept>
#include <string>

namespace mcv {

// Documented exit codes of the mcverify executable.
enum class ExitCode : int {
  kSuccess = 0,    // solved, certified, successful
  kRefuted = 1,    // a check failed or was refuted
  kBadInput = 2,   // malformed input: file, field, shape, value
  kNumerical = 3,  // numerical failure or inconclusive verification
  kService = 4,    // LLM or other service failure
};

// Base of every mcverify exception; carries the exit code the CLI maps it to.
class Error : public std::runtime_error {
 public:
  Error(ExitCode code, const std::string& what) : std::runtime_error(what), code_(code) {}
  ExitCode code() const { return code_; }

 private:
  ExitCode code_;
};

// Malformed input: the message names where (file, field, line) and what was expected.
class InputError : public Error {
 public:
  explicit InputError(const std::string& what) : Error(ExitCode::kBadInput, what) {}
};

// A numerical routine failed in a way that is not a property of the problem.
class NumericalError : public Error {
 public:
  explicit NumericalError(const std::string& what) : Error(ExitCode::kNumerical, what) {}
};

// An external service (LLM endpoint) failed.
class ServiceError : public Error {
 public:
  explicit ServiceError(const std::string& what) : Error(ExitCode::kService, what) {}
};

// Throws InputError(message) unless cond holds. For argument checks at API boundaries.
inline void require(bool cond, const std::string& message) {
  if (!cond) throw InputError(message);
}

}  // namespace mcv
