// Tests of lang/interval.h: the enclosure property on seeded random boxes and points for every operation of the
// expression engine, known enclosures, decided and undecided conditions, empty (all-NaN) results, bad boxes.

#include "lang/interval.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/rng.h"

namespace mcv::lang {
namespace {

const std::vector<std::string> kVars = {"x", "y", "z"};
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kBoxesPerExpression = 1500;
constexpr int kPointsPerBox = 12;  // plus the box's corners and centre
// A tight enclosure of an exactly known range is at most this many ulps wider at each end (the outward
// rounding of a few operations).
constexpr int kTightUlps = 16;

Interval ev(const std::string& text, std::vector<Interval> box) {
  while (box.size() < kVars.size()) box.push_back(Interval::point(0.0));
  return eval_interval(Expression::parse(text, kVars, "test"), box);
}

// Random boxes of several kinds: general, integer-valued (so equalities and floor's steps occur), straddling
// zero, degenerate (one point), and half-infinite.
class BoxGenerator {
 public:
  explicit BoxGenerator(std::uint64_t seed) : rng_(seed) {}

  std::vector<Interval> box() {
    std::vector<Interval> b;
    kind_ = static_cast<int>(pick(5));
    for (std::size_t i = 0; i < kVars.size(); ++i) b.push_back(interval());
    return b;
  }
  // A point of the box: its corners and centre first, then uniform points (integers for integer boxes).
  std::vector<double> point(const std::vector<Interval>& b, int k) {
    std::vector<double> x(b.size());
    for (std::size_t i = 0; i < b.size(); ++i) {
      const Interval& iv = b[i];
      if (k < 2) x[i] = ((k + static_cast<int>(i)) % 2 == 0) ? iv.lo : iv.hi;
      else if (k == 2 && std::isfinite(iv.lo) && std::isfinite(iv.hi)) x[i] = 0.5 * (iv.lo + iv.hi);
      else x[i] = inside(iv);
    }
    return x;
  }

 private:
  double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng_); }
  std::uint64_t pick(std::uint64_t n) { return std::uniform_int_distribution<std::uint64_t>(0, n - 1)(rng_); }
  double scale() {
    static const double kScales[] = {1e-3, 0.1, 1.0, 3.0, 10.0, 1e3};
    return kScales[pick(6)];
  }

  Interval interval() {
    switch (kind_) {
      case 1: {  // integers
        const double lo = std::floor(uniform(-5, 5));
        return {lo, lo + static_cast<double>(pick(4))};
      }
      case 2: return {-uniform(0, 1) * scale(), uniform(0, 1) * scale()};
      case 3: return Interval::point(uniform(-2, 2) * scale());
      case 4: return pick(2) ? Interval{uniform(-3, 3), kInf} : Interval{-kInf, uniform(-3, 3)};
      default: {
        const double c = std::normal_distribution<double>(0, 1)(rng_) * scale();
        const double w = uniform(0, 1) * scale() * (pick(4) == 0 ? 1e-9 : 1.0);
        return {c - w, c + w};
      }
    }
  }
  double inside(const Interval& iv) {
    if (kind_ == 1) return iv.lo + static_cast<double>(pick(static_cast<std::uint64_t>(iv.hi - iv.lo) + 1));
    if (!std::isfinite(iv.lo) || !std::isfinite(iv.hi)) {  // half-infinite: the infinite end, or a finite point
      if (pick(4) == 0) return std::isfinite(iv.lo) ? iv.hi : iv.lo;
      const double finite_end = std::isfinite(iv.lo) ? iv.lo : iv.hi;
      const double offset = uniform(0, 1) * scale() * 100.0;
      return std::isfinite(iv.lo) ? finite_end + offset : finite_end - offset;
    }
    return std::clamp(iv.lo + (iv.hi - iv.lo) * uniform(0, 1), iv.lo, iv.hi);
  }

  Rng rng_;
  int kind_ = 0;
};

// Every operator and builtin of lang/expression.h, alone and in compositions.
const char* const kExpressions[] = {
    "x + y", "x - y", "x * y", "x / y", "-x", "+x", "x ** 2", "x ** 3", "x ** 4", "x ** -1", "x ** -2", "x ** -3",
    "x ** 0.5", "x ** 1.5", "x ** -0.5", "2 ** x", "0.5 ** x", "(-2) ** x", "0 ** x", "x ** y", "pow(x, y)",
    "power(x, 3)", "sqrt(x)", "exp(x)", "log(x)", "sin(x)", "cos(x)", "tan(x)", "asin(x)", "acos(x)", "atan(x)",
    "arcsin(x)", "arccos(x)", "arctan(x)", "atan2(y, x)", "arctan2(y, x)", "tanh(x)", "sinh(x)", "cosh(x)",
    "abs(x)", "fabs(x)", "absolute(x)", "sign(x)", "floor(x)", "min(x, y, z)", "max(x, y)", "minimum(x, y)",
    "maximum(x, y)", "fmin(x, y)", "fmax(x, y)", "clip(x, y, z)", "np.clip(x, -1, 1)", "hypot(x, y)", "x < y",
    "x <= y", "x > y", "x >= y", "x == y", "x != y", "x < y < z", "x and y", "x or y", "not x", "x and y or z",
    "x if y > 0 else z", "x if y else z", "x // y", "x % y", "x // 2", "x % 3", "math.pi * x + np.e",
    "sin(x) * exp(-y) + x**2 / (1 + y**2)", "sqrt(x*x + y*y) - 1", "log(abs(x) + 1) * cos(y * z)",
    "x * y - x * z + y / (z*z + 1)", "tanh(3 * x) * (x - y) ** 2", "max(x - 1, min(y, 2)) * sign(z)",
    "atan2(sin(x), cos(y)) + hypot(x, 1)", "(x - 1) ** 2 + 100 * (y - x ** 2) ** 2", "x ** y ** z",
    "1 / (x - y) + exp(x * y)", "inf * x", "x - inf", "nan + x", "x * 0 + y", "cosh(x) - sinh(x)",
};

TEST(Interval, EnclosesEveryPointValueOnRandomBoxes) {
  std::uint64_t seed = 1;
  for (const char* text : kExpressions) {
    const Expression e = Expression::parse(text, kVars, "test");
    BoxGenerator gen(seed++);
    int failures = 0, nonnan = 0;
    for (int b = 0; b < kBoxesPerExpression && failures < 5; ++b) {
      const std::vector<Interval> box = gen.box();
      const Interval r = eval_interval(e, box);
      for (int k = 0; k < kPointsPerBox + 3; ++k) {
        const std::vector<double> x = gen.point(box, k);
        const double v = e.eval(x);
        if (std::isnan(v)) continue;
        ++nonnan;
        if (r.contains(v)) continue;
        ++failures;
        ADD_FAILURE() << text << " at (" << x[0] << ", " << x[1] << ", " << x[2] << ") = " << v << " not in ["
                      << r.lo << ", " << r.hi << "] over x in [" << box[0].lo << ", " << box[0].hi << "], y in ["
                      << box[1].lo << ", " << box[1].hi << "], z in [" << box[2].lo << ", " << box[2].hi << "]";
      }
    }
    if (std::string(text) != "nan + x") {
      EXPECT_GT(nonnan, 0) << text << ": no finite case exercised";
    }
  }
}

// The result is within kTightUlps of the exact range at both ends, and contains it.
void expect_tight(const Interval& r, double lo, double hi, const std::string& what) {
  EXPECT_LE(r.lo, lo) << what;
  EXPECT_GE(r.hi, hi) << what;
  double l = lo, h = hi;
  for (int k = 0; k < kTightUlps; ++k) {
    l = std::nextafter(l, -kInf);
    h = std::nextafter(h, kInf);
  }
  EXPECT_GE(r.lo, l) << what << ": lower bound " << r.lo << " loose against " << lo;
  EXPECT_LE(r.hi, h) << what << ": upper bound " << r.hi << " loose against " << hi;
}

// At and next to the critical points k pi / 2 (where sin and cos turn), for small and large k: the enclosure
// holds at the nearest doubles, and a box around a maximum reaches 1.
TEST(Interval, SinAndCosAtTheirCriticalPoints) {
  const Expression s = Expression::parse("sin(x)", {"x"}, "test"), c = Expression::parse("cos(x)", {"x"}, "test");
  for (int k = -4000; k <= 4000; k += 7) {
    const double t = k * (M_PI / 2);
    for (double w : {0.0, 1e-12, 1e-6}) {
      const Interval box{t - w, t + w};
      const Interval rs = eval_interval(s, &box), rc = eval_interval(c, &box);
      for (double x : {box.lo, std::nextafter(t, -kInf), t, std::nextafter(t, kInf), box.hi}) {
        if (!box.contains(x)) continue;
        EXPECT_TRUE(rs.contains(std::sin(x))) << "sin at " << x << " (k = " << k << ")";
        EXPECT_TRUE(rc.contains(std::cos(x))) << "cos at " << x << " (k = " << k << ")";
      }
      if (k % 4 == 1) {
        EXPECT_GE(rs.hi, 1.0) << "k = " << k;  // sin's maxima at pi/2 + 2 pi j
      }
    }
  }
}

// For functions monotone on the box, the enclosure is the image of the endpoints widened by a few ulps: the
// evaluator is sound without being loose.
TEST(Interval, MonotoneFunctionsAreTightOnRandomBoxes) {
  struct Case {
    const char* text;
    double (*f)(double);
    double lo, hi;  // the domain sampled
  };
  const Case cases[] = {
      {"exp(x)", [](double x) { return std::exp(x); }, -20, 20},
      {"log(x)", [](double x) { return std::log(x); }, 1e-6, 1e6},
      {"sqrt(x)", [](double x) { return std::sqrt(x); }, 0, 1e4},
      {"atan(x)", [](double x) { return std::atan(x); }, -50, 50},
      {"tanh(x)", [](double x) { return std::tanh(x); }, -5, 5},
      {"sinh(x)", [](double x) { return std::sinh(x); }, -5, 5},
      {"asin(x)", [](double x) { return std::asin(x); }, -1, 1},
      {"x ** 3", [](double x) { return x * x * x; }, -10, 10},
      {"x ** 0.5", [](double x) { return std::sqrt(x); }, 0, 100},
      {"2 * x + 1", [](double x) { return 2 * x + 1; }, -100, 100},
  };
  std::mt19937_64 rng(17);
  for (const Case& c : cases) {
    const Expression e = Expression::parse(c.text, {"x"}, "test");
    std::uniform_real_distribution<double> u(c.lo, c.hi);
    for (int k = 0; k < 500; ++k) {
      double a = u(rng), b = u(rng);
      if (a > b) std::swap(a, b);
      const Interval box{a, b};
      expect_tight(eval_interval(e, &box), c.f(a), c.f(b), std::string(c.text) + " on [" + std::to_string(a) +
                                                                ", " + std::to_string(b) + "]");
    }
  }
}

TEST(Interval, KnownEnclosures) {
  expect_tight(ev("x + y", {{1, 2}, {3, 4}}), 4, 6, "sum");
  expect_tight(ev("x * y", {{-1, 2}, {3, 4}}), -4, 8, "product");
  expect_tight(ev("x / y", {{1, 2}, {4, 8}}), 0.125, 0.5, "quotient");
  expect_tight(ev("x ** 2", {{-1, 2}}), 0, 4, "square straddling 0");
  expect_tight(ev("x ** 3", {{-2, 1}}), -8, 1, "odd power");
  expect_tight(ev("x ** -2", {{-4, -2}}), 1.0 / 16, 0.25, "negative even power");
  expect_tight(ev("x ** 0.5", {{-3, 4}}), 0, 2, "real power: the negative part is NaN");
  expect_tight(ev("sqrt(x)", {{4, 9}}), 2, 3, "sqrt");
  expect_tight(ev("sin(x)", {{0, M_PI}}), 0, 1, "sin over [0, pi]: the maximum at pi/2");
  expect_tight(ev("cos(x)", {{-1, 4}}), -1, 1, "cos over [-1, 4]: 0 and pi inside");
  expect_tight(ev("cos(x)", {{0.5, 1.0}}), std::cos(1.0), std::cos(0.5), "cos monotone");
  expect_tight(ev("exp(x)", {{0, 1}}), 1, M_E, "exp");
  expect_tight(ev("log(x)", {{1, M_E}}), 0, 1, "log");
  expect_tight(ev("atan2(y, x)", {{1, 1}, {0, 1}}), 0, M_PI / 4, "atan2 off the cut");
  expect_tight(ev("abs(x)", {{-3, 2}}), 0, 3, "abs");
  expect_tight(ev("cosh(x)", {{-1, 2}}), 1, std::cosh(2.0), "cosh: minimum 1 at 0");
  expect_tight(ev("hypot(x, y)", {{-3, 3}, {4, 4}}), 4, 5, "hypot");
  expect_tight(ev("clip(x, -1, 1)", {{-5, 0.5}}), -1, 0.5, "clip");
  expect_tight(ev("min(x, y)", {{0, 3}, {1, 2}}), 0, 2, "min");
  expect_tight(ev("x // 2", {{3, 5}}), 1, 2, "floor division");
  // The dependency problem: sound but not tight (x - x over [0, 1] is [-1, 1]).
  const Interval d = ev("x - x", {{0, 1}});
  EXPECT_LE(d.lo, -1.0);
  EXPECT_GE(d.hi, 1.0);
}

TEST(Interval, ConditionsDecideOrTakeTheHull) {
  EXPECT_EQ(ev("x < y", {{0, 1}, {2, 3}}).lo, 1.0);
  EXPECT_EQ(ev("x < y", {{0, 1}, {2, 3}}).hi, 1.0);
  EXPECT_EQ(ev("x > y", {{0, 1}, {2, 3}}).hi, 0.0);
  const Interval undecided = ev("x < y", {{0, 2}, {1, 3}});
  EXPECT_EQ(undecided.lo, 0.0);
  EXPECT_EQ(undecided.hi, 1.0);
  expect_tight(ev("x if x > 0 else -x", {{1, 2}}), 1, 2, "decided branch");
  expect_tight(ev("x if x > 0 else 10 + x", {{-1, 2}}), -1, 12, "undecided: hull of both branches");
  expect_tight(ev("x == y", {{2, 2}, {2, 2}}), 1, 1, "equal points");
  expect_tight(ev("not x", {{0, 0}}), 1, 1, "not 0");
  expect_tight(ev("x and y", {{0, 0}, {5, 6}}), 0, 0, "0 and y");
  expect_tight(ev("x or y", {{0, 0}, {5, 6}}), 5, 6, "0 or y");
}

TEST(Interval, UnboundedAndEmptyResults) {
  const Interval inv = ev("1 / x", {{-1, 1}});
  EXPECT_EQ(inv.lo, -kInf);
  EXPECT_EQ(inv.hi, kInf);
  EXPECT_TRUE(ev("sqrt(x)", {{-4, -1}}).is_empty());  // NaN everywhere
  EXPECT_TRUE(ev("log(x)", {{-4, -1}}).is_empty());
  EXPECT_TRUE(ev("asin(x)", {{2, 3}}).is_empty());
  EXPECT_TRUE(ev("sqrt(x) + 1", {{-4, -1}}).is_empty());
  expect_tight(ev("sqrt(x) ** y", {{-4, -1}, {0, 0}}), 1, 1, "pow(NaN, 0) = 1");
  EXPECT_EQ(ev("tan(x)", {{1, 2}}).hi, kInf);  // the pole at pi/2
  EXPECT_TRUE(ev("nan * x", {{0, 1}}).is_empty());
}

TEST(Interval, RejectsAnEmptyBoxNamingTheVariable) {
  const Expression e = Expression::parse("x + y", {"x", "y"}, "test");
  const std::vector<Interval> box = {{0, 1}, {2, 1}};
  try {
    eval_interval(e, box);
    ADD_FAILURE() << "accepted an empty box";
  } catch (const InputError& err) {
    EXPECT_NE(std::string(err.what()).find("variable \"y\""), std::string::npos) << err.what();
  }
}

}  // namespace
}  // namespace mcv::lang
