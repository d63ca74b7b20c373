// Fuzz test of the design language and of the expression engine: random, generated and mutated programs never
// crash, hang or throw anything but LangError / InputError. Fixed seeds; every case is cheap (small step limit),
// so the 100,000 language cases finish in seconds on one core.

#include <gtest/gtest.h>

#include <chrono>
#include <random>
#include <string>
#include <vector>

#include "lang/evaluator.h"
#include "lang/expression.h"
#include "tests/lang/fuzz_fixture.h"

namespace mcv::lang {
namespace {

#ifndef MCV_LANG_FUZZ_CASES
#define MCV_LANG_FUZZ_CASES 100000
#endif
constexpr int kCases = MCV_LANG_FUZZ_CASES;
constexpr int kExpressionCases = kCases / 5;

using Rng = std::mt19937_64;

int pick(Rng& rng, int n) { return static_cast<int>(rng() % static_cast<std::uint64_t>(n)); }
template <typename T>
const T& one_of(Rng& rng, const std::vector<T>& v) { return v[pick(rng, static_cast<int>(v.size()))]; }

using fuzz_fixture::measurements;
using fuzz_fixture::registry;

// ---- a generator of plausible programs ----
class Gen {
 public:
  explicit Gen(Rng& rng) : rng_(rng) {}

  std::string expr(int depth) {
    if (depth <= 0 || pick(rng_, 3) == 0) return atom();
    switch (pick(rng_, 14)) {
      case 0: return sub(depth) + " " + one_of(rng_, ops_) + " " + sub(depth);
      case 1: return "-" + sub(depth);
      case 2: return "(" + expr(depth - 1) + ")";
      case 3: return sub(depth) + " " + one_of(rng_, cmps_) + " " + sub(depth);
      case 4: return sub(depth) + " if " + sub(depth) + " else " + sub(depth);
      case 5: return "[" + list(depth - 1) + "]";
      case 6: return one_of(rng_, fns1_) + "(" + expr(depth - 1) + ")";
      case 7: return one_of(rng_, fns2_) + "(" + expr(depth - 1) + ", " + expr(depth - 1) + ")";
      case 8: return "np.array([" + list(depth - 1) + "])";
      case 9: return sub(depth) + "[" + index(depth - 1) + "]";
      case 10: return sub(depth) + one_of(rng_, attrs_);
      case 11: return "{\"" + one_of(rng_, keys_) + "\": " + expr(depth - 1) + "}";
      case 12: return "not " + sub(depth);
      default: return sub(depth) + " and " + sub(depth);
    }
  }

  // Every name the generator uses is defined first, so that most programs get past the checker.
  std::string program() {
    std::string s = pick(rng_, 8) ? "import numpy as np\n" : "";
    s += "x = 1.5\ny = np.zeros(3)\nv = np.array([1.0, 2.0, 3.0])\nM = np.eye(3)\ntheta = 0.1\n"
         "A = np.ones((3, 3))\nstate = np.zeros(4)\nout = {\"k\": 1}\ni = 0\nw = [1, 2]\n"
         "inputs = {\"measured_ee_pose\": np.zeros(6), \"task_u\": [1.0]}\n";
    const int defs = pick(rng_, 3);
    for (int d = 0; d < defs; ++d) {
      s += "def " + std::string(d == 0 ? "f" : "g") + "(inputs" + (pick(rng_, 2) ? ", x=1.0" : "") + "):\n";
      if (pick(rng_, 4)) s += "    v = inputs[\"measured_ee_pose\"]\n    y = np.zeros(3)\n    M = np.eye(2)\n";
      const int m = 1 + pick(rng_, 4);
      for (int k = 0; k < m; ++k) s += stmt("    ", 2, true);
      s += "    return " + expr(2) + "\n";
    }
    const int n = 1 + pick(rng_, 4);
    for (int k = 0; k < n; ++k) s += stmt("", 2, false);
    return s;
  }

 private:
  std::string atom() {
    switch (pick(rng_, 7)) {
      case 0: return one_of(rng_, numbers_);
      case 1: return "\"" + one_of(rng_, keys_) + "\"";
      case 2: return one_of(rng_, calls_);
      default: return one_of(rng_, names_);
    }
  }
  // An operand: atoms as they are, anything else in parentheses (keeps the text valid Python).
  std::string sub(int depth) {
    if (pick(rng_, 2)) return atom();
    return "(" + expr(depth - 1) + ")";
  }
  std::string list(int depth) {
    std::string s;
    const int n = pick(rng_, 5);
    for (int k = 0; k < n; ++k) s += (k ? ", " : "") + expr(depth);
    return s;
  }
  std::string index(int depth) {
    switch (pick(rng_, 5)) {
      case 0: return one_of(rng_, numbers_) + ":" + one_of(rng_, numbers_);
      case 1: return ":, " + one_of(rng_, numbers_);
      case 2: return "\"" + one_of(rng_, keys_) + "\"";
      case 3: return "::-1";
      default: return expr(depth);
    }
  }
  std::string stmt(const std::string& ind, int depth, bool in_def) {
    const std::string name = one_of(rng_, targets_);
    switch (pick(rng_, depth > 0 ? 12 : 7)) {
      case 0: return ind + name + "[" + (pick(rng_, 2) ? one_of(rng_, numbers_) : index(1)) + "] = " + expr(2) + "\n";
      case 1: return ind + name + " " + one_of(rng_, aug_) + " " + expr(2) + "\n";
      case 2: return ind + name + ", y = " + expr(1) + ", " + expr(1) + "\n";
      case 3: return ind + name + ".append(" + expr(1) + ")\n";
      case 4: return ind + (pick(rng_, 4) ? name + " = " + expr(1) : one_of(rng_, oddities_)) + "\n";
      case 7: case 8: {
        std::string s = ind + "if " + expr(2) + ":\n" + stmt(ind + "    ", depth - 1, in_def);
        if (pick(rng_, 2)) s += ind + "elif " + expr(1) + ":\n" + stmt(ind + "    ", depth - 1, in_def);
        if (pick(rng_, 2)) s += ind + "else:\n" + stmt(ind + "    ", depth - 1, in_def);
        return s;
      }
      case 9: case 10:
        return ind + "for i in range(" + one_of(rng_, bounds_) + "):\n" + stmt(ind + "    ", depth - 1, in_def);
      case 11: return in_def ? ind + "return " + expr(2) + "\n" : ind + name + " = " + expr(3) + "\n";
      default: return ind + name + " = " + expr(3) + "\n";
    }
  }

  Rng& rng_;
  const std::vector<std::string> ops_ = {"+", "-", "*", "/", "**", "@", "//", "%"};
  const std::vector<std::string> aug_ = {"+=", "-=", "*=", "/=", "@="};
  const std::vector<std::string> cmps_ = {"<", "<=", ">", ">=", "==", "!="};
  const std::vector<std::string> fns1_ = {"np.sin", "np.sqrt", "np.zeros", "np.ones", "np.eye", "np.diag", "len",
                                          "abs", "float", "int", "np.linalg.norm", "np.transpose", "max", "min",
                                          "np.hstack", "np.vstack", "np.concatenate", "sum", "np.sum", "round",
                                          "np.linalg.inv", "f", "g", "gain.k", "np.exp", "math.log", "LQR"};
  const std::vector<std::string> fns2_ = {"np.dot", "np.maximum", "np.arctan2", "np.reshape", "np.cross", "max",
                                          "min", "np.concatenate", "np.zeros", "np.eye", "f", "LQR", "np.outer",
                                          "np.linalg.solve", "np.full", "inputs.get"};
  const std::vector<std::string> attrs_ = {".T", ".shape", ".size", ".copy()", ".flatten()", ".ndim", ".k",
                                           ".item()", ".keys()", ".reshape(-1)", ".FORCE", ".sum()"};
  const std::vector<std::string> names_ = {"x", "y", "v", "M", "inputs", "i", "theta", "A", "state", "out",
                                           "ControlMode.FORCE", "gain", "math.pi", "np.pi", "x", "v", "y"};
  const std::vector<std::string> targets_ = {"x", "y", "v", "M", "i", "theta", "A", "state", "out", "w"};
  const std::vector<std::string> numbers_ = {"0", "1", "2", "3", "-1", "0.5", "1e3", "1e300", "7", "6", "-3", "10"};
  const std::vector<std::string> keys_ = {"measured_ee_pose", "measured_joint_states", "PolePin", "positions",
                                          "velocities", "task_u", "x", "missing"};
  const std::vector<std::string> calls_ = {"np.zeros(3)", "np.eye(2)", "np.array([[1, 2], [3, 4]])",
                                           "inputs[\"measured_ee_pose\"]", "np.ones((2, 3))", "[1, 2, 3]",
                                           "inputs[\"measured_joint_states\"][\"PolePin\"][\"positions\"][0]",
                                           "LQR(A=np.eye(2), B=np.ones((2, 1)))", "f(inputs)", "np.zeros(1000)"};
  const std::vector<std::string> bounds_ = {"0", "1", "3", "5", "2, 6", "10, 0, -3", "100000", "1000"};
  const std::vector<std::string> oddities_ = {"pass", "import math", "import os", "while True:", "global x",
                                              "lambda: 1", "return 1", "print(x)", "def h():", "\"\"\"doc\"\"\"",
                                              "x = y = 2", "del x", "from numpy import zeros"};
};

// Programs that type-check by construction (scalars and 3-vectors), so that most of them reach the evaluator.
class TypedGen {
 public:
  explicit TypedGen(Rng& rng) : rng_(rng) {}

  std::string program() {
    std::string s = "import numpy as np\nx = 0.5\ntheta = 0.1\nv = np.array([1.0, -2.0, 0.5])\ny = np.zeros(3)\n"
                    "M = np.eye(3)\n";
    for (int k = 0, n = 1 + pick(rng_, 4); k < n; ++k) s += stmt("");
    s += "def f(inputs, gain=2.0):\n    p = inputs[\"measured_ee_pose\"]\n    v = p[0:3]\n    y = p[3:]\n"
         "    x = inputs[\"measured_joint_states\"][\"PolePin\"][\"positions\"][0]\n    theta = gain\n";
    for (int k = 0, n = 1 + pick(rng_, 5); k < n; ++k) s += stmt("    ");
    s += "    return {\"u\": " + vec(2) + ", \"s\": " + scalar(2) + "}\n";
    s += "r = f({\"measured_ee_pose\": np.ones(6), \"measured_joint_states\": {\"PolePin\": {\"positions\": [0.2]}}})\n";
    return s;
  }

 private:
  std::string scalar(int d) {
    static const std::vector<std::string> kAtoms = {"x", "theta", "1", "2.5", "-1", "0.5", "v[0]", "v[-1]", "M[1, 2]",
                                                    "len(v)", "np.linalg.norm(v)", "y[1]", "np.pi", "float(v[2])"};
    static const std::vector<std::string> kOps = {"+", "-", "*", "/", "**"};
    static const std::vector<std::string> kFns = {"np.sin", "np.cos", "abs", "np.sqrt", "np.tanh", "np.exp", "float"};
    if (d <= 0 || pick(rng_, 3) == 0) return one_of(rng_, kAtoms);
    switch (pick(rng_, 5)) {
      case 0: return "(" + scalar(d - 1) + " " + one_of(rng_, kOps) + " " + scalar(d - 1) + ")";
      case 1: return one_of(rng_, kFns) + "(" + scalar(d - 1) + ")";
      case 2: return "max(" + scalar(d - 1) + ", " + scalar(d - 1) + ")";
      case 3: return "(" + scalar(d - 1) + " if " + scalar(d - 1) + " > " + scalar(d - 1) + " else " + scalar(d - 1) + ")";
      default: return vec(d - 1) + " @ " + vec(d - 1);
    }
  }
  std::string vec(int d) {
    static const std::vector<std::string> kAtoms = {"v", "y", "np.zeros(3)", "np.ones(3)", "M[0]", "M[:, 1]"};
    if (d <= 0 || pick(rng_, 3) == 0) return one_of(rng_, kAtoms);
    switch (pick(rng_, 6)) {
      case 0: return "(" + vec(d - 1) + " + " + vec(d - 1) + ")";
      case 1: return "(" + scalar(d - 1) + " * " + vec(d - 1) + ")";
      case 2: return "(M @ " + vec(d - 1) + ")";
      case 3: return "np.clip(" + vec(d - 1) + ", -1, 1)";
      case 4: return "np.array([" + scalar(d - 1) + ", " + scalar(d - 1) + ", " + scalar(d - 1) + "])";
      default: return "np.concatenate([" + vec(d - 1) + "[0:2], [" + scalar(d - 1) + "]])";
    }
  }
  std::string stmt(const std::string& ind) {
    switch (pick(rng_, 7)) {
      case 0: return ind + "x = " + scalar(3) + "\n";
      case 1: return ind + "v = " + vec(3) + "\n";
      case 2: return ind + "y[" + std::to_string(pick(rng_, 4) - 1) + "] = " + scalar(2) + "\n";
      case 3: return ind + "for i in range(" + std::to_string(pick(rng_, 5)) + "):\n" + ind + "    y[i % 3] = " + scalar(2) + "\n";
      case 4: return ind + "if " + scalar(2) + " > " + scalar(1) + ":\n" + ind + "    x = " + scalar(2) + "\n" + ind +
                     "else:\n" + ind + "    x = " + scalar(2) + "\n";
      case 5: return ind + "M[" + std::to_string(pick(rng_, 3)) + ", :] = " + vec(2) + "\n";
      default: return ind + "theta += " + scalar(2) + "\n";
    }
  }
  Rng& rng_;
};

std::string mutate(std::string s, Rng& rng) {
  static const std::string kChars = " \n\t()[]{}:,.=+-*/@#'\"\\0123456789abexyz_<>!%";
  const int n = 1 + pick(rng, 4);
  for (int k = 0; k < n; ++k) {
    if (s.empty()) s = "x";
    const std::size_t at = rng() % s.size();
    switch (pick(rng, 7)) {
      case 0: s.erase(at, 1 + rng() % 4); break;
      case 1: s.insert(at, 1, kChars[rng() % kChars.size()]); break;
      case 2: s[at] = kChars[rng() % kChars.size()]; break;
      case 3: s.insert(at, "    "); break;
      case 4: {  // duplicate a line
        const std::size_t b = s.rfind('\n', at), e = s.find('\n', at);
        const std::size_t lo = b == std::string::npos ? 0 : b + 1, hi = e == std::string::npos ? s.size() : e;
        s.insert(lo, s.substr(lo, hi - lo) + "\n");
        break;
      }
      case 5: s.resize(at); break;
      default: s.insert(at, one_of(rng, std::vector<std::string>{"(", "[", "**", " if ", "\n  ", "1e9", "-", "."}));
    }
  }
  return s;
}

std::string token_soup(Rng& rng) {
  static const std::vector<std::string> kTokens = {
      "x", "y", "np", ".", "zeros", "(", ")", "[", "]", "{", "}", ":", ",", "=", "+", "-", "*", "**", "/", "@",
      "1", "2.5", "1e-3", "\"s\"", "if", "else", "elif", "for", "in", "range", "def", "return", "and", "or",
      "not", "True", "None", "\n", "\n    ", "\n        ", " ", "#c\n", "import", "numpy", "as", "while",
      "lambda", "\\\n", "'''", "inputs", "<", "==", ";", "append", "T"};
  std::string s;
  const int n = 1 + pick(rng, 40);
  for (int k = 0; k < n; ++k) s += one_of(rng, kTokens) + (pick(rng, 2) ? " " : "");
  return s;
}

struct Tally {
  int compiled = 0, ran = 0, called_ok = 0, lang_errors = 0, input_errors = 0;
};

// Runs one case; returns false (with a message) when something other than LangError / InputError escaped.
bool run_case(const std::string& text, const Builtins& b, Tally* t, std::string* failure) {
  CompileOptions opts;
  opts.limits.max_steps = 5000;
  opts.globals = {"external"};
  try {
    try {
      const Program p = compile(text, "fuzz", b, opts);
      ++t->compiled;
      Environment env;
      env.globals["external"] = Value::number(1.0);
      env = run(p, env);
      ++t->ran;
      for (const auto& fn : p.functions()) {
        try {
          call(p, env, fn, {measurements()});
          ++t->called_ok;
        } catch (const LangError&) {
          ++t->lang_errors;
        }
        try {
          call(p, env, fn, {Value::number(0.5)}, {{"x", Value::vector(Eigen::VectorXd::Ones(3))}});
        } catch (const LangError&) {
          ++t->lang_errors;
        }
      }
    } catch (const LangError& e) {
      ++t->lang_errors;
      if (e.line() < 1 || e.column() < 1 || e.step() != "fuzz") {
        *failure = std::string("LangError without a location: ") + e.what();
        return false;
      }
    } catch (const InputError&) {
      ++t->input_errors;
    }
  } catch (const std::exception& e) {
    *failure = std::string("unexpected exception: ") + e.what();
    return false;
  } catch (...) {
    *failure = "unexpected non-standard exception";
    return false;
  }
  return true;
}

TEST(LangFuzz, RandomGeneratedAndMutatedProgramsNeverCrashOrThrowOtherErrors) {
  Rng rng(0x5eed2026);
  const Builtins b = registry();
  Gen gen(rng);
  TypedGen typed(rng);
  std::vector<std::string> corpus;
  for (int k = 0; k < 32; ++k) corpus.push_back(gen.program());
  for (int k = 0; k < 32; ++k) corpus.push_back(typed.program());
  Tally t;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < kCases; ++i) {
    std::string text;
    switch (i % 5) {
      case 0: text = gen.program(); break;
      case 1: text = typed.program(); break;
      case 2: case 3: text = mutate(one_of(rng, corpus), rng); break;
      default: text = token_soup(rng); break;
    }
    std::string failure;
    if (!run_case(text, b, &t, &failure)) {
      ADD_FAILURE() << "case " << i << ": " << failure << "\n--- program ---\n" << text << "\n---";
      return;
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // The generator must reach the evaluator often, or the test proves little.
  EXPECT_GT(t.compiled, kCases / 8);
  EXPECT_GT(t.ran, kCases / 10);
  EXPECT_GT(t.called_ok, kCases / 20);
  RecordProperty("seconds", std::to_string(seconds));
  std::printf("lang fuzz: %d cases, %d compiled, %d ran, %d calls ok, %d LangErrors, %d InputErrors, %.1f s\n",
              kCases, t.compiled, t.ran, t.called_ok, t.lang_errors, t.input_errors, seconds);
}

std::string random_expression(Rng& rng, int depth) {
  static const std::vector<std::string> kAtoms = {"x", "y", "z", "1", "0", "2.5", "-1", "1e-3", "pi", "e", "np.pi",
                                                  "inf", "nan", "w", "1e308"};
  static const std::vector<std::string> kOps = {"+", "-", "*", "/", "**", "//", "%", "<", ">=", "==", "and", "or"};
  static const std::vector<std::string> kFns = {"sin", "cos", "tan", "asin", "acos", "atan", "exp", "log", "sqrt",
                                                "abs", "tanh", "sinh", "cosh", "sign", "floor", "np.sin", "math.sqrt"};
  static const std::vector<std::string> kFns2 = {"atan2", "min", "max", "pow", "hypot", "np.maximum"};
  if (depth <= 0 || pick(rng, 4) == 0) return one_of(rng, kAtoms);
  switch (pick(rng, 7)) {
    case 0: return random_expression(rng, depth - 1) + " " + one_of(rng, kOps) + " " + random_expression(rng, depth - 1);
    case 1: return "-" + random_expression(rng, depth - 1);
    case 2: return "(" + random_expression(rng, depth - 1) + ")";
    case 3: return one_of(rng, kFns) + "(" + random_expression(rng, depth - 1) + ")";
    case 4: return one_of(rng, kFns2) + "(" + random_expression(rng, depth - 1) + ", " + random_expression(rng, depth - 1) + ")";
    case 5: return "clip(" + random_expression(rng, depth - 1) + ", -1, 1)";
    default: return random_expression(rng, depth - 1) + " if " + random_expression(rng, depth - 1) + " else " +
                    random_expression(rng, depth - 1);
  }
}

TEST(ExpressionFuzz, RandomAndMutatedExpressionsNeverCrash) {
  Rng rng(0xe8e8);
  const std::vector<std::string> vars = {"x", "y", "z"};
  int parsed = 0, errors = 0;
  for (int i = 0; i < kExpressionCases; ++i) {
    std::string text = random_expression(rng, 6);
    if (i % 2) text = mutate(text, rng);
    try {
      const Expression f = Expression::parse(text, vars, "fuzz");
      ++parsed;
      const double p[3] = {0.3, -0.7, 2.0};
      const double v = f.eval(p);
      const std::string s = f.to_string();
      const Expression g = Expression::parse(s, vars, "fuzz");
      const double w = g.eval(p);
      ASSERT_TRUE((std::isnan(v) && std::isnan(w)) || v == w) << text << " -> " << s;
      ASSERT_EQ(g.to_string(), s) << text;
      const Expression d = f.derivative(static_cast<std::size_t>(i % 3));
      (void)d.eval(p);
      ExpressionSet set;
      set.add(f);
      set.add(d);
      double out[2];
      set.eval(p, out);
      ASSERT_TRUE((std::isnan(out[0]) && std::isnan(v)) || out[0] == v) << text;
    } catch (const InputError&) {
      ++errors;
    }
  }
  EXPECT_GT(parsed, kExpressionCases / 3);
  std::printf("expression fuzz: %d cases, %d parsed, %d InputErrors\n", kExpressionCases, parsed, errors);
}

}  // namespace
}  // namespace mcv::lang
