// Tests of lang/expression.h: values, precedence, derivatives against finite differences, round trips, errors.

#include "lang/expression.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "core/error.h"

namespace mcv::lang {
namespace {

const std::vector<std::string> kVars = {"x1", "x2", "x3", "u0"};
// Values are exact in double for most hand computations; transcendental ones agree to a few ulps.
constexpr double kValueTol = 1e-14;

double ev(const std::string& text, std::vector<double> values = {0.3, -1.2, 2.5, 0.7},
          const std::vector<std::string>& vars = kVars) {
  return Expression::parse(text, vars, "test").eval(values.data());
}

std::string error_of(const std::string& text, const std::vector<std::string>& vars = kVars,
                     const std::string& where = "spec.json: field \"dynamics.x1\"") {
  try {
    Expression::parse(text, vars, where);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(Expression, ValuesAgainstHandComputation) {
  const double x1 = 0.3, x2 = -1.2, x3 = 2.5, u0 = 0.7;
  EXPECT_DOUBLE_EQ(ev("x1 + 2*x2 - x3/4"), x1 + 2 * x2 - x3 / 4);
  EXPECT_NEAR(ev("sin(x1)*cos(x2) + np.exp(-x3) - math.sqrt(u0)"),
              std::sin(x1) * std::cos(x2) + std::exp(-x3) - std::sqrt(u0), kValueTol);
  EXPECT_NEAR(ev("atan2(x2, x1) + hypot(x1, x2) + tanh(u0) + sinh(x1) + cosh(x1)"),
              std::atan2(x2, x1) + std::hypot(x1, x2) + std::tanh(u0) + std::sinh(x1) + std::cosh(x1), kValueTol);
  EXPECT_NEAR(ev("asin(x1) + acos(x1) + atan(x2) + tan(x1) + log(x3)"),
              std::asin(x1) + std::acos(x1) + std::atan(x2) + std::tan(x1) + std::log(x3), kValueTol);
  EXPECT_DOUBLE_EQ(ev("abs(x2) + sign(x2) + floor(x3) + pow(x3, 2)"), 1.2 - 1 + 2 + 6.25);
  EXPECT_DOUBLE_EQ(ev("min(x1, x2, x3) + max(x1, x2) + clip(x3, -1, 1) + clip(x2, -1, 1)"), -1.2 + 0.3 + 1 - 1);
  EXPECT_DOUBLE_EQ(ev("np.pi + math.e + pi"), 2 * M_PI + M_E);
  EXPECT_DOUBLE_EQ(ev("1e-3 * 2.5e2 + .5 + 1."), 0.25 + 0.5 + 1.0);
  EXPECT_DOUBLE_EQ(ev("x1 if x2 > 0 else u0"), u0);
  EXPECT_DOUBLE_EQ(ev("x1 if x2 < 0 else u0"), x1);
  EXPECT_DOUBLE_EQ(ev("(x1 < x3) + (x1 >= x3) * 10 + (x1 == 0.3) * 100 + (x1 != 0.3) * 1000"), 101);
  EXPECT_DOUBLE_EQ(ev("x2 < x1 < x3"), 1.0);  // chained
  EXPECT_DOUBLE_EQ(ev("x1 < x2 < x3"), 0.0);
  EXPECT_DOUBLE_EQ(ev("7 // 2 + 7 % 3 + (-7) // 2 + (-7) % 3"), 3 + 1 - 4 + 2);  // Python floor semantics
  EXPECT_DOUBLE_EQ(ev("not x1 or 5"), 5.0);
  EXPECT_DOUBLE_EQ(ev("x1 and 5"), 5.0);
  EXPECT_DOUBLE_EQ(ev("np.arctan2(1, 1) * 4"), M_PI);
  EXPECT_DOUBLE_EQ(ev("True + False"), 1.0);
}

TEST(Expression, Precedence) {
  EXPECT_DOUBLE_EQ(ev("-x1**2"), -0.09);       // -(x**2)
  EXPECT_DOUBLE_EQ(ev("(-x1)**2"), 0.09);
  EXPECT_DOUBLE_EQ(ev("2**3**2"), 512.0);      // right-associative
  EXPECT_DOUBLE_EQ(ev("(2**3)**2"), 64.0);
  EXPECT_DOUBLE_EQ(ev("2**-1"), 0.5);
  EXPECT_DOUBLE_EQ(ev("1 + 2 * 3 - 4 / 2"), 5.0);
  EXPECT_DOUBLE_EQ(ev("8 / 4 / 2"), 1.0);      // left-associative
  EXPECT_DOUBLE_EQ(ev("8 - 4 - 2"), 2.0);
  EXPECT_DOUBLE_EQ(ev("-2**2 + 1"), -3.0);
  EXPECT_DOUBLE_EQ(ev("1 if 0 else 2 if 0 else 3"), 3.0);
  EXPECT_DOUBLE_EQ(ev("1 + 1 if 0 else 5"), 5.0);  // the conditional is loosest
}

TEST(Expression, NaNPropagates) {
  const double nan = std::nan("");
  std::vector<double> v = {nan, 1.0, 2.0, 3.0};
  for (const char* text : {"x1 + x2", "min(x1, x2)", "max(x2, x1)", "clip(x1, 0, 1)", "sign(x1)", "x1 < x2",
                           "x2 if x1 else x3", "x1 and x2", "not x1", "abs(x1)"}) {
    EXPECT_TRUE(std::isnan(ev(text, v))) << text;
  }
}

TEST(Expression, VariableShadowsConstant) {
  EXPECT_DOUBLE_EQ(ev("e + 1", {2.0}, {"e"}), 3.0);
}

// Central differences: error ~ h^2 f''' / 6 (truncation) + eps |f| / h (rounding); with h = 1e-5 and the test
// functions below (derivatives of order <= 3 bounded by ~1e2 on the sample box), 1e-6 relative with an absolute
// floor of 1e-6 bounds both terms comfortably.
constexpr double kStep = 1e-5;
constexpr double kFdTol = 1e-6;

TEST(Expression, DerivativeMatchesCentralDifferences) {
  const std::vector<std::string> texts = {
      "x1*x2 + x3**3 - u0/x3",
      "sin(x1)*cos(x2)*exp(-x3) + tan(u0)",
      "sqrt(x3) + log(x3 + 1) + tanh(x1*x2) + sinh(u0) - cosh(x2)",
      "atan2(x2, x3) + hypot(x1, x3) + atan(x1) + asin(u0/2) + acos(x1/2)",
      "x3**x1 + 2**x2 + pow(x3, u0)",
      "abs(x1 - 0.25) + min(x1, x2) + max(x2, u0) + clip(x1, -0.5, 0.5)",
      "x1**2 if x2 > 0 else -x3*x1",
      "sign(x1)*x2 + floor(x3)*u0",
      "(x1 > 0 and x2) + (x1 < 0 or x3) + 9.81*sin(x1)/(0.5 + x3**2)",
      "-(x1 - x2)**2 / 2 + x1 // 1",
  };
  std::mt19937_64 rng(20261213);
  std::uniform_real_distribution<double> box(-0.9, 0.9);
  int checked = 0;
  for (const auto& text : texts) {
    const Expression f = Expression::parse(text, kVars, "test");
    for (std::size_t i = 0; i < kVars.size(); ++i) {
      const Expression df = f.derivative(i);
      for (int s = 0; s < 20; ++s) {
        std::vector<double> x = {box(rng), box(rng), 1.0 + std::fabs(box(rng)), box(rng)};
        // Keep clear of kinks and jumps (distance > 10 h), where a difference quotient is meaningless.
        auto near_kink = [&](const std::vector<double>& p) {
          return std::fabs(p[0] - 0.25) < 1e-3 || std::fabs(p[0]) < 1e-3 || std::fabs(p[1]) < 1e-3 ||
                 std::fabs(p[0] - p[1]) < 1e-3 || std::fabs(p[1] - p[3]) < 1e-3 ||
                 std::fabs(std::fabs(p[0]) - 0.5) < 1e-3 || std::fabs(p[2] - std::round(p[2])) < 1e-3 ||
                 std::fabs(p[0] - std::round(p[0])) < 1e-3;
        };
        if (near_kink(x)) continue;
        std::vector<double> xp = x, xm = x;
        xp[i] += kStep;
        xm[i] -= kStep;
        const double fd = (f.eval(xp) - f.eval(xm)) / (2 * kStep);
        const double an = df.eval(x);
        EXPECT_NEAR(an, fd, kFdTol * std::max(1.0, std::fabs(fd))) << text << " d/d" << kVars[i];
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 700);
}

TEST(Expression, DerivativeIsSimplified) {
  const Expression f = Expression::parse("3*x1 + x2**2 + sin(u0)", kVars, "t");
  EXPECT_EQ(f.derivative(0).to_string(), "3");
  EXPECT_EQ(f.derivative(1).to_string(), "2 * x2");
  EXPECT_EQ(f.derivative(2).to_string(), "0");
  EXPECT_EQ(f.derivative(3).to_string(), "cos(u0)");
  EXPECT_TRUE(f.derivative(2).is_constant());
  EXPECT_EQ(Expression::parse("abs(x1)", kVars, "t").derivative(0).to_string(), "sign(x1)");
  EXPECT_EQ(Expression::parse("x1 if x2 > 0 else 2*x1", kVars, "t").derivative(0).to_string(),
            "1 if x2 > 0 else 2");
  EXPECT_EQ(Expression::parse("floor(x1) + sign(x1)", kVars, "t").derivative(0).to_string(), "0");
  EXPECT_THROW(f.derivative(4), InputError);
}

TEST(Expression, DependsOn) {
  const Expression f = Expression::parse("x1 * 0 + x2 + sin(u0)", kVars, "t");
  EXPECT_FALSE(f.depends_on(0));
  EXPECT_TRUE(f.depends_on(1));
  EXPECT_FALSE(f.depends_on(2));
  EXPECT_TRUE(f.depends_on(3));
  EXPECT_EQ(f.variables(), kVars);
}

TEST(Expression, RoundTripThroughText) {
  const std::vector<std::string> texts = {
      "-x1**2", "(-x1)**2", "2**3**2", "(x1**x2)**x3", "x1 - (x2 - x3)", "x1 / (x2 * x3)", "x1 - -x2",
      "-(x1 + x2) * x3", "x1 if x2 > 0 else x3 if u0 < 0 else 1", "(x1 if x2 else x3) + 1", "not (x1 and x2) or x3",
      "(x1 < x2) < x3", "x1 < x2 < x3", "clip(x1, -1, 1) * min(x2, x3, u0)", "0.1 + 1e-300 * x1 + 123456789.123",
      "x1**-2", "2**-x1", "x1 // x2 + x1 % x2", "sqrt(-1) + x1", "1/0 - x1", "(-3)**x1", "-3 * x1",
      "np.pi * math.e * x1", "atan2(x1, x2) * hypot(x2, x3)",
  };
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> box(0.1, 2.0);
  for (const auto& text : texts) {
    const Expression f = Expression::parse(text, kVars, "t");
    const std::string s = f.to_string();
    const Expression g = Expression::parse(s, kVars, "t");
    EXPECT_EQ(g.to_string(), s) << text;
    for (int k = 0; k < 5; ++k) {
      std::vector<double> x = {box(rng), box(rng), box(rng), box(rng)};
      const double a = f.eval(x), b = g.eval(x);
      if (std::isnan(a)) {
        EXPECT_TRUE(std::isnan(b)) << text << " -> " << s;
      } else {
        EXPECT_EQ(a, b) << text << " -> " << s;  // bit-identical: same operations in the same order
      }
    }
  }
  // Derivatives round-trip too.
  const Expression f = Expression::parse("sin(x1)**2 / (1 + x2**2) + clip(x3, 0, u0)", kVars, "t");
  for (std::size_t i = 0; i < 4; ++i) {
    const std::string s = f.derivative(i).to_string();
    EXPECT_EQ(Expression::parse(s, kVars, "t").to_string(), s);
  }
}

TEST(Expression, ErrorsNameWhereWhatAndColumn) {
  EXPECT_EQ(error_of("x1 + x4"),
            "spec.json: field \"dynamics.x1\": column 6: unknown variable \"x4\"; known: x1, x2, x3, u0");
  EXPECT_EQ(error_of("1+sin(x1, x2)"),
            "spec.json: field \"dynamics.x1\": column 3: sin expects 1 argument, found 2");
  EXPECT_EQ(error_of("np.atan2(x1)"),
            "spec.json: field \"dynamics.x1\": column 1: np.atan2 expects 2 arguments, found 1");
  EXPECT_EQ(error_of("min(x1)"), "spec.json: field \"dynamics.x1\": column 1: min expects at least 2 arguments, found 1");
  EXPECT_EQ(error_of("(x1 + x2"),
            "spec.json: field \"dynamics.x1\": column 1: expected a closing bracket for this \"(\", found end of text");
  EXPECT_EQ(error_of("x1 + x2)"),
            "spec.json: field \"dynamics.x1\": column 8: expected no closing bracket without an opening one, found \")\"");
  EXPECT_EQ(error_of("x1 x2"),
            "spec.json: field \"dynamics.x1\": column 4: expected an operator or the end of the expression, found \"x2\"");
  EXPECT_EQ(error_of("x1 + 2 3"),
            "spec.json: field \"dynamics.x1\": column 8: expected an operator or the end of the expression, found number 3");
  EXPECT_EQ(error_of(""), "spec.json: field \"dynamics.x1\": column 1: expected an expression, found end of text");
  EXPECT_EQ(error_of("   "), "spec.json: field \"dynamics.x1\": column 4: expected an expression, found end of text");
  EXPECT_EQ(error_of("x1 +"), "spec.json: field \"dynamics.x1\": column 5: expected an expression, found end of text");
  EXPECT_EQ(error_of("foo(x1)", kVars, "w"),
            "w: column 1: unknown function \"foo\"; known: sin, cos, tan, asin, arcsin, acos, arccos, atan, arctan, "
            "atan2, arctan2, exp, log, sqrt, abs, absolute, fabs, tanh, sinh, cosh, min, max, minimum, maximum, "
            "fmin, fmax, clip, sign, pow, power, hypot, floor");
  EXPECT_EQ(error_of("x1 $ 2", kVars, "w"),
            "w: column 4: expected a name, number, string, operator or delimiter, found \"$\"");
  EXPECT_EQ(error_of("x1 @ x2", kVars, "w"),
            "w: column 1: expected a scalar operator, found \"@\" (matrix product of scalars)");
  EXPECT_EQ(error_of("x1[0]", kVars, "w"),
            "w: column 1: expected a real-valued expression, found an indexing \"[...]\" (variables are scalars)");
  EXPECT_EQ(error_of("np.foo", kVars, "w"), "w: column 1: unknown constant \"np.foo\"; known: pi, e, inf, nan");
  EXPECT_EQ(error_of("x1.T", kVars, "w"),
            "w: column 1: expected a variable, constant or function, found attribute access \".T\"");
  EXPECT_EQ(error_of("x1 +\n  x9", kVars, "w"), "w: line 2, column 3: unknown variable \"x9\"; known: x1, x2, x3, u0");
  EXPECT_EQ(error_of("sin", kVars, "w"), "w: column 1: expected a value, found the function \"sin\" without a call");
  EXPECT_EQ(error_of("1e", kVars, "w"), "w: column 3: expected digits of the exponent, found end of text");
  EXPECT_EQ(error_of("x", {}, "w"), "w: column 1: unknown variable \"x\"; known: none");
  EXPECT_EQ(error_of("x1", {"x1", "x1"}, "w"), "w: variable \"x1\" is listed twice");
  // Nesting is bounded so that hostile text cannot exhaust the stack.
  EXPECT_EQ(error_of(std::string(70, '(') + "x1" + std::string(70, ')'), kVars, "w"),
            "w: column 65: expected at most 64 levels of nesting, found \"(\"; split the expression into named "
            "intermediate values");
  EXPECT_EQ(ev(std::string(60, '(') + "x1" + std::string(60, ')')), 0.3);
}

TEST(ExpressionSet, EvaluatesAllOutputsWithSharedSubexpressions) {
  const std::vector<std::string> vars = {"theta", "omega", "u"};
  ExpressionSet set;
  set.add(Expression::parse("omega", vars, "f0"));
  set.add(Expression::parse("9.81 * sin(theta) - 0.1 * omega + u * cos(theta)", vars, "f1"));
  set.add(Expression::parse("sin(theta) * cos(theta)", vars, "f2"));
  ASSERT_EQ(set.size(), 3u);
  const double x[3] = {0.2, -0.5, 1.5};
  double out[3];
  set.eval(x, out);
  EXPECT_DOUBLE_EQ(out[0], -0.5);
  EXPECT_DOUBLE_EQ(out[1], 9.81 * std::sin(0.2) + 0.05 + 1.5 * std::cos(0.2));
  EXPECT_DOUBLE_EQ(out[2], std::sin(0.2) * std::cos(0.2));
  for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(out[k], set[k].eval(x));
  EXPECT_THROW(set.add(Expression::parse("x", {"x"}, "g")), InputError);
}

TEST(ExpressionSet, ConcurrentFirstEvaluation) {
  // Compilation happens on first use; threads racing on it must all see the right program.
  const std::vector<std::string> vars = {"a", "b"};
  for (int round = 0; round < 20; ++round) {
    ExpressionSet set;
    for (int k = 0; k < 30; ++k)
      set.add(Expression::parse("a * " + std::to_string(k) + " + sin(b) ** 2", vars, "t"));
    std::vector<std::thread> threads;
    std::vector<int> wrong(4, 0);
    for (int t = 0; t < 4; ++t) {
      threads.emplace_back([&, t] {
        const double x[2] = {0.5, 0.25};
        double out[30];
        for (int rep = 0; rep < 50; ++rep) {
          set.eval(x, out);
          for (int k = 0; k < 30; ++k)
            if (out[k] != 0.5 * k + std::pow(std::sin(0.25), 2)) ++wrong[t];
        }
      });
    }
    for (auto& th : threads) th.join();
    for (int t = 0; t < 4; ++t) EXPECT_EQ(wrong[t], 0);
  }
}

TEST(ExpressionSet, LargeExpressionReusesRegisters) {
  // A long sum of 900 terms: the register program must stay far below kMaxRegisters.
  std::string text = "0";
  for (int k = 0; k < 900; ++k) text += " + " + std::to_string(k % 7) + " * sin(x1 * " + std::to_string(k) + ")";
  const Expression f = Expression::parse(text, kVars, "t");
  double want = 0;
  for (int k = 0; k < 900; ++k) want += (k % 7) * std::sin(0.3 * k);
  const double x[4] = {0.3, 0, 0, 0};
  EXPECT_NEAR(f.eval(x), want, 1e-10);
  // Deeper trees are rejected with a message, never a stack overflow.
  std::string deep = "x1";
  for (int k = 0; k < 5000; ++k) deep += " + x1";
  EXPECT_EQ(error_of(deep, kVars, "w"),
            "w: column 20006: expected an expression at most 1000 operations deep, found a deeper expression; split it "
            "into named intermediate values");
}

}  // namespace
}  // namespace mcv::lang

namespace mcv::lang {
namespace {

// explain_nonfinite names the operation where a non-finite value arises from finite operands, following only
// the branch a select takes.
TEST(Expression, ExplainsNonFiniteValues) {
  const std::vector<std::string> v = {"p", "q"};
  auto why = [&](const std::string& text, double p, double q) {
    const double values[2] = {p, q};
    return Expression::parse(text, v, "t").explain_nonfinite(values);
  };
  EXPECT_EQ(why("sqrt(p - 2) + q", 0.5, 1.0), "sqrt(p - 2) = nan: square root of a negative number (p - 2 = -1.5)");
  EXPECT_EQ(why("q / (p - 1)", 1.0, 2.0), "q / (p - 1) = inf: division by zero (q = 2, p - 1 = 0)");
  EXPECT_EQ(why("3 * log(p)", 0.0, 0.0), "log(p) = -inf: log of 0 (p = 0)");
  EXPECT_EQ(why("log(p)", -1.0, 0.0), "log(p) = nan: log of a negative number (p = -1)");
  EXPECT_EQ(why("p ** 0.5", -4.0, 0.0), "p ** 0.5 = nan: a negative number to a non-integer power (p = -4)");
  EXPECT_EQ(why("exp(p)", 1000.0, 0.0), "exp(p) = inf: overflow beyond 1.8e308 (p = 1000)");
  EXPECT_EQ(why("asin(p)", 2.0, 0.0), "asin(p) = nan: asin of a number outside [-1, 1] (p = 2)");
  EXPECT_EQ(why("p + q", NAN, 1.0), "p = nan: the variable itself is not finite");
  // The branch not taken does not matter; the taken one is followed down to the division.
  EXPECT_EQ(why("1 / q if p > 0 else sqrt(-1 - p)", 1.0, 2.0), "");
  EXPECT_EQ(why("1 / q if p > 0 else 2 * sqrt(-1 - p)", -0.5, 2.0),
            "sqrt(-1 - p) = nan: square root of a negative number (-1 - p = -0.5)");
  EXPECT_EQ(why("sin(p) + q", 1.0, 2.0), "");  // finite: nothing to explain
}

TEST(Expression, UnknownNamesSuggestTheClosest) {
  EXPECT_EQ(error_of("sqrtt(x1)", kVars, "w").rfind("w: column 1: unknown function \"sqrtt\"; did you mean \"sqrt\"?; known: sin,", 0),
            0u);
  EXPECT_NE(error_of("theta + 1", {"theta_dot", "tehta"}, "w").find("unknown variable \"theta\"; did you mean \"tehta\"?"),
            std::string::npos);
}

}  // namespace
}  // namespace mcv::lang
