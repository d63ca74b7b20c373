#pragma once
// Sound interval evaluation of a compiled expression (lang/expression.h) over a box of its variables.
//
// eval_interval(e, box) returns an interval [lo, hi] with this guarantee: for every point x of the box (x_i in
// box[i]) at which e.eval(x) is not NaN, both e.eval(x) (the double the register program computes) and the exact
// real value of the expression at x lie in [lo, hi]. Points where the value is NaN (sqrt or log of a negative,
// 0 * inf, asin outside [-1, 1], ...) are not in any set {e <= c}, so they need no enclosure; an interval with
// lo > hi (Interval::empty()) means every point of the box evaluates to NaN. Endpoints may be infinite.
//
// Rounding: every operation computes its endpoints in round-to-nearest and then widens them outward with
// std::nextafter: by 1 ulp after + - * / and sqrt (IEEE 754 rounds them correctly, error <= 1/2 ulp), by
// kLibmUlps after the libm functions (exp log sin cos tan asin acos atan atan2 sinh cosh tanh hypot pow), whose
// documented glibc error bound is <= 2 ulp on x86-64 and aarch64: 2 ulp for the endpoint's own rounding and 2
// for the rounding of the point evaluation it must contain. Exact operations (unary -, abs, min, max, clip,
// sign, floor, comparisons, and/or/not, conditionals) are not widened. The floating-point rounding mode is never
// changed (fesetround would not make libm functions round outward).
//
// Operations, each over its whole domain:
//   + - * (0 * inf at an endpoint counts as 0), / (a divisor interval containing 0 gives [-inf, inf]),
//   ** and pow with an integer constant exponent (even/odd/negative powers exact in shape), with a real constant
//   exponent (base restricted to x >= 0, where it is defined), with a constant base, and with both variable
//   (corners of the box when the base is > 0, [-inf, inf] otherwise);
//   sin cos (critical points k*pi/2 located with a slack far above the rounding error), tan (a pole inside gives
//   [-inf, inf]), asin acos atan atan2 (the corners, or [-pi, pi] when the box meets the branch cut x <= 0,
//   y = 0), exp log sqrt sinh cosh tanh hypot abs sign floor min max clip;
//   comparisons give [1, 1] or [0, 0] when decided on the whole box and [0, 1] otherwise; `a if c else b`
//   gives the branch c selects when c is decided and the hull of both branches otherwise; and/or/not alike.
// // and % are lowered by the expression engine to floor and arithmetic, so they are covered too. Anything this
// cannot bound tightly it bounds by [-inf, inf], which is always sound.
//
// Cost: one pass over the register program with intervals in place of doubles (a fixed-size array on the C++
// stack, no heap allocation), a few times the cost of eval().

#include <limits>
#include <vector>

#include "lang/expression.h"

namespace mcv::lang {

// [lo, hi], an aggregate (Interval{lo, hi}; default-initialised members are indeterminate, like Eigen's, so
// that register arrays cost nothing to create).
struct Interval {
  double lo, hi;

  static Interval entire() {
    return {-std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  }
  static Interval empty() {
    return {std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  }
  static Interval point(double x) { return {x, x}; }
  bool is_empty() const { return lo > hi; }
  bool contains(double x) const { return lo <= x && x <= hi; }
};

// Extra outward steps (ulps) after a libm function; see above.
inline constexpr int kLibmUlps = 4;

// The enclosure described above. box[i] bounds e.variables()[i]; box must hold e.variables().size() intervals
// with lo <= hi (infinite endpoints allowed), otherwise throws InputError naming the variable. Safe from several
// threads at once.
Interval eval_interval(const Expression& e, const Interval* box);
inline Interval eval_interval(const Expression& e, const std::vector<Interval>& box) {
  return eval_interval(e, box.data());
}

}  // namespace mcv::lang
