#include "lang/interval.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.h"
#include "lang/expression_ops.h"

namespace mcv::lang {
namespace {

using detail::Op;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846;
// Beyond this |argument| sin, cos and tan are bounded by their whole range rather than by locating critical
// points (the spacing of doubles there approaches the period).
constexpr double kMaxPeriodicArgument = 1e9;
// Slack, relative to max(1, |x|), with which a critical point c = phase + k * period is taken to lie in [lo, hi]:
// far above the ~1e-16 relative error of computing c in double, so none is missed; a spurious one only widens.
constexpr double kCriticalPointSlack = 1e-12;

// ---- rounding ----
double down(double x, int ulps) {
  for (int k = 0; k < ulps; ++k) x = std::nextafter(x, -kInf);
  return x;
}
double up(double x, int ulps) {
  for (int k = 0; k < ulps; ++k) x = std::nextafter(x, kInf);
  return x;
}
// [lo, hi] widened outward by `ulps`. A NaN endpoint (inf - inf or inf / inf at the bounds) becomes infinite.
Interval widened(double lo, double hi, int ulps) {
  if (std::isnan(lo)) lo = -kInf;
  if (std::isnan(hi)) hi = kInf;
  return {down(lo, ulps), up(hi, ulps)};
}
Interval rounded(double lo, double hi) { return widened(lo, hi, 1); }  // after + - * / sqrt
Interval libm(double lo, double hi) { return widened(lo, hi, kLibmUlps); }
Interval nonnegative(Interval a) { return {std::max(a.lo, 0.0), a.hi}; }  // for results that are >= 0 exactly

// ---- set helpers (an empty interval is the identity of hull) ----
Interval hull(const Interval& a, const Interval& b) {
  if (a.is_empty()) return b;
  if (b.is_empty()) return a;
  return {std::min(a.lo, b.lo), std::max(a.hi, b.hi)};
}
bool is_zero(const Interval& a) { return a.lo == 0.0 && a.hi == 0.0; }
bool excludes_zero(const Interval& a) { return a.lo > 0.0 || a.hi < 0.0; }
Interval constant(double v) { return std::isnan(v) ? Interval::empty() : Interval::point(v); }

// f non-decreasing (increasing) or non-increasing (decreasing) on a.
template <class F>
Interval increasing(F f, const Interval& a) {
  return libm(f(a.lo), f(a.hi));
}
template <class F>
Interval decreasing(F f, const Interval& a) {
  return libm(f(a.hi), f(a.lo));
}

// ---- arithmetic ----
Interval add(const Interval& a, const Interval& b) { return rounded(a.lo + b.lo, a.hi + b.hi); }
Interval sub(const Interval& a, const Interval& b) { return rounded(a.lo - b.hi, a.hi - b.lo); }
// 0 * inf at a bound counts as 0: the products of the points near it are finite or NaN (excluded).
double times(double x, double y) { return (x == 0.0 || y == 0.0) ? 0.0 : x * y; }
Interval mul(const Interval& a, const Interval& b) {
  const double p[4] = {times(a.lo, b.lo), times(a.lo, b.hi), times(a.hi, b.lo), times(a.hi, b.hi)};
  return rounded(*std::min_element(p, p + 4), *std::max_element(p, p + 4));
}
Interval div(const Interval& a, const Interval& b) {
  if (!excludes_zero(b)) return Interval::entire();
  const double q[4] = {a.lo / b.lo, a.lo / b.hi, a.hi / b.lo, a.hi / b.hi};
  for (double v : q)
    if (std::isnan(v)) return Interval::entire();  // inf / inf: the quotients near it take any value
  return rounded(*std::min_element(q, q + 4), *std::max_element(q, q + 4));
}
Interval abs_of(const Interval& a) {
  if (a.lo >= 0.0) return a;
  if (a.hi <= 0.0) return {-a.hi, -a.lo};
  return {0.0, std::max(-a.lo, a.hi)};
}
Interval square(const Interval& a) {
  const Interval m = abs_of(a);
  return nonnegative(rounded(m.lo * m.lo, m.hi * m.hi));
}
Interval sqrt_of(const Interval& a) {
  if (a.hi < 0.0) return Interval::empty();
  return nonnegative(rounded(std::sqrt(std::max(a.lo, 0.0)), std::sqrt(a.hi)));
}

// ---- powers ----
// x**n for an integer n != 0: monotone on a when a has one sign (or n is odd and positive).
Interval pow_integer(const Interval& a, double n) {
  if (n < 0.0 && a.contains(0.0)) return Interval::entire();  // the pole at 0 (+-inf with the sign of the zero)
  const double f0 = std::pow(a.lo, n), f1 = std::pow(a.hi, n);
  const bool even = std::fmod(n, 2.0) == 0.0;
  if (even && a.lo < 0.0 && a.hi > 0.0) return nonnegative(libm(0.0, std::max(f0, f1)));
  const Interval r = libm(std::min(f0, f1), std::max(f0, f1));
  return even ? nonnegative(r) : r;
}
// x**k for a finite non-integer k: monotone on x >= 0, NaN for finite x < 0, and pow(-inf, k) = (+inf if k > 0
// else +0) by C99 Annex F.
Interval pow_real(const Interval& a, double k) {
  const Interval at_minus_infinity = a.lo == -kInf ? Interval::point(k > 0.0 ? kInf : 0.0) : Interval::empty();
  if (a.hi < 0.0) return at_minus_infinity;
  const double f0 = std::pow(std::max(a.lo, 0.0), k), f1 = std::pow(a.hi, k);
  return hull(nonnegative(libm(std::min(f0, f1), std::max(f0, f1))), at_minus_infinity);
}
Interval pow_constant_exponent(const Interval& a, double k) {
  if (k == 0.0) return Interval::point(1.0);  // pow(x, 0) = 1, even for x NaN
  if (!std::isfinite(k)) return Interval::entire();
  if (a.is_empty()) return Interval::empty();
  return std::floor(k) == k ? pow_integer(a, k) : pow_real(a, k);
}
Interval pow_constant_base(double b, const Interval& y) {
  if (b == 1.0) return Interval::point(1.0);  // pow(1, y) = 1, even for y NaN
  if (y.is_empty()) return Interval::empty();
  if (!(b > 0.0 && std::isfinite(b))) return Interval::entire();  // zero, negative, infinite or NaN base
  const double f0 = std::pow(b, y.lo), f1 = std::pow(b, y.hi);  // monotone in y
  return nonnegative(libm(std::min(f0, f1), std::max(f0, f1)));
}
// x**y: for x > 0 monotone in each argument along every edge of the box, so the corners bound it.
Interval pow_general(const Interval& a, const Interval& y) {
  Interval r = Interval::empty();
  if (!a.is_empty() && !y.is_empty()) {
    if (!(a.lo > 0.0)) return Interval::entire();  // zero or negative bases: not bounded tightly
    const double c[4] = {std::pow(a.lo, y.lo), std::pow(a.lo, y.hi), std::pow(a.hi, y.lo), std::pow(a.hi, y.hi)};
    r = nonnegative(libm(*std::min_element(c, c + 4), *std::max_element(c, c + 4)));
  }
  // pow(x, 0) = 1 even for x NaN and pow(1, y) = 1 even for y NaN.
  if (y.contains(0.0) || a.contains(1.0)) r = hull(r, Interval::point(1.0));
  return r;
}

// ---- elementary functions ----
// Whether phase + k * period lies in [lo, hi] (grown by the slack) for some integer k; hi - lo < period.
bool hits(double lo, double hi, double phase, double period) {
  const double s = kCriticalPointSlack * std::max({1.0, std::abs(lo), std::abs(hi)});
  const double k = std::floor((lo - s - phase) / period);
  for (double j = k; j <= k + 2.0; j += 1.0) {  // k, k + 1, k + 2 cover the error of k itself
    const double c = phase + j * period;
    if (c >= lo - s && c <= hi + s) return true;
  }
  return false;
}
bool periodic_argument_too_wide(const Interval& a, double width) {
  return !std::isfinite(a.lo) || !std::isfinite(a.hi) || a.hi - a.lo >= width ||
         std::max(std::abs(a.lo), std::abs(a.hi)) > kMaxPeriodicArgument;
}
// sin or cos: between critical points the function is monotone, so the endpoints bound it.
template <class F>
Interval sinusoid(F f, const Interval& a, double max_at, double min_at) {
  if (periodic_argument_too_wide(a, 2.0 * kPi)) return libm(-1.0, 1.0);
  const double f0 = f(a.lo), f1 = f(a.hi);
  const double hi = hits(a.lo, a.hi, max_at, 2.0 * kPi) ? 1.0 : std::max(f0, f1);
  const double lo = hits(a.lo, a.hi, min_at, 2.0 * kPi) ? -1.0 : std::min(f0, f1);
  return libm(lo, hi);
}
Interval tan_of(const Interval& a) {
  if (periodic_argument_too_wide(a, kPi) || hits(a.lo, a.hi, 0.5 * kPi, kPi)) return Interval::entire();
  return increasing([](double x) { return std::tan(x); }, a);
}
Interval asin_of(const Interval& a) {
  if (a.hi < -1.0 || a.lo > 1.0) return Interval::empty();
  return increasing([](double x) { return std::asin(x); }, Interval{std::max(a.lo, -1.0), std::min(a.hi, 1.0)});
}
Interval acos_of(const Interval& a) {
  if (a.hi < -1.0 || a.lo > 1.0) return Interval::empty();
  return decreasing([](double x) { return std::acos(x); }, Interval{std::max(a.lo, -1.0), std::min(a.hi, 1.0)});
}
Interval log_of(const Interval& a) {
  if (a.hi < 0.0) return Interval::empty();
  return increasing([](double x) { return std::log(x); }, Interval{std::max(a.lo, 0.0), a.hi});
}
// atan2(y, x) is continuous and has no critical point off the branch cut {x <= 0, y = 0}: corners bound it there.
Interval atan2_of(const Interval& y, const Interval& x) {
  if (y.contains(0.0) && x.lo <= 0.0) return libm(-kPi, kPi);
  const double c[4] = {std::atan2(y.lo, x.lo), std::atan2(y.lo, x.hi), std::atan2(y.hi, x.lo),
                       std::atan2(y.hi, x.hi)};
  return libm(*std::min_element(c, c + 4), *std::max_element(c, c + 4));
}
Interval hypot_of(const Interval& a, const Interval& b) {
  if (a.is_empty() || b.is_empty()) {  // hypot(+-inf, NaN) = inf, otherwise NaN
    const Interval& other = a.is_empty() ? b : a;
    const bool infinite = !other.is_empty() && (other.lo == -kInf || other.hi == kInf);
    return infinite ? Interval::point(kInf) : Interval::empty();
  }
  const Interval p = abs_of(a), q = abs_of(b);
  return nonnegative(libm(std::hypot(p.lo, q.lo), std::hypot(p.hi, q.hi)));
}

// ---- order, logic, selection (exact) ----
Interval min_of(const Interval& a, const Interval& b) { return {std::min(a.lo, b.lo), std::min(a.hi, b.hi)}; }
Interval max_of(const Interval& a, const Interval& b) { return {std::max(a.lo, b.lo), std::max(a.hi, b.hi)}; }
double sign(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }
Interval truth(bool certainly_true, bool certainly_false) {
  if (certainly_true) return Interval::point(1.0);
  if (certainly_false) return Interval::point(0.0);
  return {0.0, 1.0};
}
bool disjoint(const Interval& a, const Interval& b) { return a.hi < b.lo || b.hi < a.lo; }
bool same_point(const Interval& a, const Interval& b) { return a.lo == a.hi && b.lo == b.hi && a.lo == b.lo; }
// a and b = (b if a != 0 else a); a or b = (a if a != 0 else b); strict in a only.
Interval logical_and(const Interval& a, const Interval& b) {
  if (a.is_empty()) return Interval::empty();
  const Interval zero = a.contains(0.0) ? Interval::point(0.0) : Interval::empty();
  return is_zero(a) ? zero : hull(zero, b);
}
Interval logical_or(const Interval& a, const Interval& b) {
  if (a.is_empty()) return Interval::empty();
  const Interval nonzero = is_zero(a) ? Interval::empty() : a;
  return a.contains(0.0) ? hull(nonzero, b) : nonzero;
}
Interval select(const Interval& c, const Interval& then, const Interval& otherwise) {
  if (c.is_empty()) return Interval::empty();
  Interval r = is_zero(c) ? Interval::empty() : then;
  if (c.contains(0.0)) r = hull(r, otherwise);
  return r;
}

// ---- dispatch ----
enum class Shape { kUnary, kBinary, kImmediate, kClip, kOther };
Shape shape(Op op) {
  switch (op) {
    case Op::kAdd: case Op::kSub: case Op::kMul: case Op::kDiv: case Op::kAtan2: case Op::kMin: case Op::kMax:
    case Op::kLt: case Op::kLe: case Op::kGt: case Op::kGe: case Op::kEq: case Op::kNe:
      return Shape::kBinary;
    case Op::kAddK: case Op::kSubK: case Op::kKSub: case Op::kMulK: case Op::kDivK: case Op::kKDiv:
      return Shape::kImmediate;
    case Op::kClip: return Shape::kClip;
    case Op::kConst: case Op::kVar: case Op::kStore: case Op::kPow: case Op::kPowK: case Op::kKPow:
    case Op::kHypot: case Op::kAnd: case Op::kOr: case Op::kSelect:
      return Shape::kOther;
    default: return Shape::kUnary;
  }
}

Interval unary(Op op, const Interval& a) {
  switch (op) {
    case Op::kNeg: return {-a.hi, -a.lo};
    case Op::kSquare: return square(a);
    case Op::kSqrt: return sqrt_of(a);
    case Op::kAbs: return abs_of(a);
    case Op::kSin: return sinusoid([](double x) { return std::sin(x); }, a, 0.5 * kPi, -0.5 * kPi);
    case Op::kCos: return sinusoid([](double x) { return std::cos(x); }, a, 0.0, kPi);
    case Op::kTan: return tan_of(a);
    case Op::kAsin: return asin_of(a);
    case Op::kAcos: return acos_of(a);
    case Op::kAtan: return increasing([](double x) { return std::atan(x); }, a);
    case Op::kExp: return nonnegative(increasing([](double x) { return std::exp(x); }, a));
    case Op::kLog: return log_of(a);
    case Op::kTanh: return increasing([](double x) { return std::tanh(x); }, a);
    case Op::kSinh: return increasing([](double x) { return std::sinh(x); }, a);
    case Op::kCosh: return increasing([](double x) { return std::cosh(x); }, abs_of(a));  // even
    case Op::kSign: return {sign(a.lo), sign(a.hi)};
    case Op::kFloor: return {std::floor(a.lo), std::floor(a.hi)};
    case Op::kNot: return truth(is_zero(a), excludes_zero(a));
    default: return Interval::entire();
  }
}

Interval binary(Op op, const Interval& a, const Interval& b) {
  switch (op) {
    case Op::kAdd: return add(a, b);
    case Op::kSub: return sub(a, b);
    case Op::kMul: return mul(a, b);
    case Op::kDiv: return div(a, b);
    case Op::kAtan2: return atan2_of(a, b);
    case Op::kMin: return min_of(a, b);
    case Op::kMax: return max_of(a, b);
    case Op::kLt: return truth(a.hi < b.lo, a.lo >= b.hi);
    case Op::kLe: return truth(a.hi <= b.lo, a.lo > b.hi);
    case Op::kGt: return truth(a.lo > b.hi, a.hi <= b.lo);
    case Op::kGe: return truth(a.lo >= b.hi, a.hi < b.lo);
    case Op::kEq: return truth(same_point(a, b), disjoint(a, b));
    case Op::kNe: return truth(disjoint(a, b), same_point(a, b));
    default: return Interval::entire();
  }
}

// x op imm or imm op x.
Interval immediate(Op op, const Interval& x, const Interval& k) {
  switch (op) {
    case Op::kAddK: return add(x, k);
    case Op::kSubK: return sub(x, k);
    case Op::kKSub: return sub(k, x);
    case Op::kMulK: return mul(x, k);
    case Op::kDivK: return div(x, k);
    case Op::kKDiv: return div(k, x);
    default: return Interval::entire();
  }
}

// The operations that can give a number from a NaN operand, each with its own rule.
Interval non_strict(Op op, const detail::Instr& in, const Interval* r) {
  switch (op) {
    case Op::kPow: return pow_general(r[in.a], r[in.b]);
    case Op::kPowK: return pow_constant_exponent(r[in.a], in.imm);
    case Op::kKPow: return pow_constant_base(in.imm, r[in.a]);
    case Op::kHypot: return hypot_of(r[in.a], r[in.b]);
    case Op::kAnd: return logical_and(r[in.a], r[in.b]);
    case Op::kOr: return logical_or(r[in.a], r[in.b]);
    case Op::kSelect: return select(r[in.a], r[in.b], r[in.c]);
    default: return Interval::entire();
  }
}

// Every other operation is NaN when an operand is NaN: an empty operand gives an empty result.
Interval step(const detail::Instr& in, const Interval* r) {
  const Op op = static_cast<Op>(in.op);
  const Shape s = shape(op);
  if (s == Shape::kOther) return non_strict(op, in, r);
  const Interval& a = r[in.a];
  if (a.is_empty()) return Interval::empty();
  if (s == Shape::kUnary) return unary(op, a);
  if (s == Shape::kImmediate) {
    const Interval k = constant(in.imm);
    return k.is_empty() ? k : immediate(op, a, k);
  }
  const Interval& b = r[in.b];
  if (b.is_empty()) return Interval::empty();
  if (s == Shape::kBinary) return binary(op, a, b);
  const Interval& c = r[in.c];  // clip(x, lo, hi) = min(max(x, lo), hi), as the double evaluator computes it
  return c.is_empty() ? c : min_of(max_of(a, b), c);
}

Interval run(const detail::Program& program, const Interval* box) {
  Interval r[Expression::kMaxRegisters];
  Interval out = Interval::entire();
  for (const detail::Instr& in : program.code) {
    switch (static_cast<Op>(in.op)) {
      case Op::kConst: r[in.dst] = constant(in.imm); break;
      case Op::kVar: r[in.dst] = box[in.a]; break;
      case Op::kStore: out = r[in.a]; break;  // an Expression has the one output 0
      default: r[in.dst] = step(in, r); break;
    }
  }
  return out;
}

}  // namespace

Interval eval_interval(const Expression& e, const Interval* box) {
  const std::vector<std::string>& vars = e.variables();
  for (std::size_t i = 0; i < vars.size(); ++i)
    if (!(box[i].lo <= box[i].hi))
      throw InputError("eval_interval: the interval of variable \"" + vars[i] + "\" is empty or NaN ([" +
                       std::to_string(box[i].lo) + ", " + std::to_string(box[i].hi) + "])");
  return run(e.program(), box);
}

}  // namespace mcv::lang
