#include "lang/expression.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <algorithm>
#include <atomic>
#include <limits>
#include <map>
#include <tuple>
#include <unordered_map>

#include "core/error.h"
#include "core/suggest.h"
#include "lang/expression_ops.h"
#include "lang/lang_error.h"
#include "lang/parser.h"

namespace mcv::lang {
namespace detail {

struct Node {
  Op op = Op::kConst;
  double value = 0.0;    // kConst
  std::size_t var = 0;   // kVar
  NodePtr a, b, c;       // operands; kSelect: a = condition, b = then, c = otherwise
};

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

inline double cmp(bool r, double x, double y) { return (std::isnan(x) || std::isnan(y)) ? kNaN : (r ? 1.0 : 0.0); }

inline double apply(Op op, double x, double y, double z) {
  switch (op) {
    case Op::kNeg: return -x;
    case Op::kAdd: return x + y;
    case Op::kSub: return x - y;
    case Op::kMul: return x * y;
    case Op::kDiv: return x / y;
    case Op::kPow: return std::pow(x, y);
    case Op::kSin: return std::sin(x);
    case Op::kCos: return std::cos(x);
    case Op::kTan: return std::tan(x);
    case Op::kAsin: return std::asin(x);
    case Op::kAcos: return std::acos(x);
    case Op::kAtan: return std::atan(x);
    case Op::kAtan2: return std::atan2(x, y);
    case Op::kExp: return std::exp(x);
    case Op::kLog: return std::log(x);
    case Op::kSqrt: return std::sqrt(x);
    case Op::kAbs: return std::fabs(x);
    case Op::kTanh: return std::tanh(x);
    case Op::kSinh: return std::sinh(x);
    case Op::kCosh: return std::cosh(x);
    case Op::kMin: return (std::isnan(x) || std::isnan(y)) ? kNaN : (y < x ? y : x);
    case Op::kMax: return (std::isnan(x) || std::isnan(y)) ? kNaN : (y > x ? y : x);
    case Op::kClip: {
      if (std::isnan(x) || std::isnan(y) || std::isnan(z)) return kNaN;
      const double v = x < y ? y : x;
      return v > z ? z : v;
    }
    case Op::kSign: return std::isnan(x) ? kNaN : (x > 0 ? 1.0 : (x < 0 ? -1.0 : 0.0));
    case Op::kHypot: return std::hypot(x, y);
    case Op::kFloor: return std::floor(x);
    case Op::kLt: return cmp(x < y, x, y);
    case Op::kLe: return cmp(x <= y, x, y);
    case Op::kGt: return cmp(x > y, x, y);
    case Op::kGe: return cmp(x >= y, x, y);
    case Op::kEq: return cmp(x == y, x, y);
    case Op::kNe: return cmp(x != y, x, y);
    case Op::kAnd: return std::isnan(x) ? kNaN : (x != 0.0 ? y : x);
    case Op::kOr: return std::isnan(x) ? kNaN : (x != 0.0 ? x : y);
    case Op::kNot: return std::isnan(x) ? kNaN : (x == 0.0 ? 1.0 : 0.0);
    case Op::kSelect: return std::isnan(x) ? kNaN : (x != 0.0 ? y : z);
    case Op::kSquare: return x * x;
    case Op::kConst: case Op::kVar: case Op::kStore: case Op::kAddK: case Op::kSubK: case Op::kKSub:
    case Op::kMulK: case Op::kDivK: case Op::kKDiv: case Op::kPowK: case Op::kKPow: break;
  }
  return kNaN;
}

int arity(Op op) {
  switch (op) {
    case Op::kConst: case Op::kVar: return 0;
    case Op::kAdd: case Op::kSub: case Op::kMul: case Op::kDiv: case Op::kPow: case Op::kAtan2: case Op::kMin:
    case Op::kMax: case Op::kHypot: case Op::kLt: case Op::kLe: case Op::kGt: case Op::kGe: case Op::kEq:
    case Op::kNe: case Op::kAnd: case Op::kOr: return 2;
    case Op::kClip: case Op::kSelect: return 3;
    default: return 1;
  }
}

// ---- construction with simplification ----
NodePtr constant(double v) {
  auto n = std::make_shared<Node>();
  n->op = Op::kConst;
  n->value = v;
  return n;
}
NodePtr variable(std::size_t i) {
  auto n = std::make_shared<Node>();
  n->op = Op::kVar;
  n->var = i;
  return n;
}
bool is_const(const NodePtr& n) { return n->op == Op::kConst; }
bool is_value(const NodePtr& n, double v) { return is_const(n) && n->value == v; }
bool same(const NodePtr& x, const NodePtr& y) {
  if (x == y) return true;
  if (x->op != y->op) return false;
  if (x->op == Op::kConst)  // NaNs of any sign print alike, so they are alike here too
    return (std::isnan(x->value) && std::isnan(y->value)) || std::memcmp(&x->value, &y->value, sizeof(double)) == 0;
  if (x->op == Op::kVar) return x->var == y->var;
  return false;
}

NodePtr make(Op op, NodePtr a, NodePtr b = nullptr, NodePtr c = nullptr) {
  const int n = arity(op);
  const bool all_const = is_const(a) && (n < 2 || is_const(b)) && (n < 3 || is_const(c));
  if (all_const) return constant(apply(op, a->value, n >= 2 ? b->value : 0.0, n >= 3 ? c->value : 0.0));
  switch (op) {
    case Op::kNeg:
      if (a->op == Op::kNeg) return a->a;
      break;
    case Op::kAdd:
      if (is_value(a, 0.0)) return b;
      if (is_value(b, 0.0)) return a;
      if (b->op == Op::kNeg) return make(Op::kSub, a, b->a);
      break;
    case Op::kSub:
      if (is_value(b, 0.0)) return a;
      if (is_value(a, 0.0)) return make(Op::kNeg, b);
      if (b->op == Op::kNeg) return make(Op::kAdd, a, b->a);
      break;
    case Op::kMul:
      if (is_value(a, 0.0) || is_value(b, 0.0)) return constant(0.0);
      if (is_value(a, 1.0)) return b;
      if (is_value(b, 1.0)) return a;
      if (is_value(a, -1.0)) return make(Op::kNeg, b);
      if (is_value(b, -1.0)) return make(Op::kNeg, a);
      break;
    case Op::kDiv:
      if (is_value(a, 0.0)) return constant(0.0);
      if (is_value(b, 1.0)) return a;
      if (is_value(b, -1.0)) return make(Op::kNeg, a);
      break;
    case Op::kPow:
      if (is_value(b, 1.0)) return a;
      if (is_value(b, 0.0)) return constant(1.0);
      break;
    case Op::kSelect:
      if (is_const(a) && !std::isnan(a->value)) return a->value != 0.0 ? b : c;
      if (same(b, c)) return b;
      break;
    default: break;
  }
  auto node = std::make_shared<Node>();
  node->op = op;
  node->a = std::move(a);
  node->b = std::move(b);
  node->c = std::move(c);
  return node;
}

// ---- derivative ----
class Differentiator {
 public:
  explicit Differentiator(std::size_t var) : var_(var) {}

  NodePtr d(const NodePtr& n) {
    auto it = memo_.find(n.get());
    if (it != memo_.end()) return it->second;
    NodePtr r = compute(n);
    memo_.emplace(n.get(), r);
    return r;
  }

 private:
  NodePtr compute(const NodePtr& n) {
    const NodePtr& a = n->a;
    const NodePtr& b = n->b;
    const NodePtr& c = n->c;
    auto one = [] { return constant(1.0); };
    switch (n->op) {
      case Op::kConst: return constant(0.0);
      case Op::kVar: return constant(n->var == var_ ? 1.0 : 0.0);
      case Op::kNeg: return make(Op::kNeg, d(a));
      case Op::kAdd: return make(Op::kAdd, d(a), d(b));
      case Op::kSub: return make(Op::kSub, d(a), d(b));
      case Op::kMul: return make(Op::kAdd, make(Op::kMul, d(a), b), make(Op::kMul, a, d(b)));
      case Op::kDiv:
        return make(Op::kSub, make(Op::kDiv, d(a), b),
                    make(Op::kDiv, make(Op::kMul, a, d(b)), make(Op::kMul, b, b)));
      case Op::kPow: {
        // d(a^b) = b a^(b-1) da + a^b log(a) db; each term only when its derivative is non-zero.
        const NodePtr da = d(a), db = d(b);
        NodePtr t1 = is_value(da, 0.0) ? constant(0.0)
                                       : make(Op::kMul, make(Op::kMul, b, make(Op::kPow, a, make(Op::kSub, b, one()))), da);
        NodePtr t2 = is_value(db, 0.0) ? constant(0.0)
                                       : make(Op::kMul, make(Op::kMul, n, make(Op::kLog, a)), db);
        return make(Op::kAdd, t1, t2);
      }
      case Op::kSin: return make(Op::kMul, make(Op::kCos, a), d(a));
      case Op::kCos: return make(Op::kNeg, make(Op::kMul, make(Op::kSin, a), d(a)));
      case Op::kTan: return make(Op::kMul, make(Op::kAdd, one(), make(Op::kMul, n, n)), d(a));
      case Op::kAsin:
        return make(Op::kDiv, d(a), make(Op::kSqrt, make(Op::kSub, one(), make(Op::kMul, a, a))));
      case Op::kAcos:
        return make(Op::kNeg, make(Op::kDiv, d(a), make(Op::kSqrt, make(Op::kSub, one(), make(Op::kMul, a, a)))));
      case Op::kAtan: return make(Op::kDiv, d(a), make(Op::kAdd, one(), make(Op::kMul, a, a)));
      case Op::kAtan2:  // atan2(y, x): (x dy - y dx) / (x^2 + y^2)
        return make(Op::kDiv, make(Op::kSub, make(Op::kMul, b, d(a)), make(Op::kMul, a, d(b))),
                    make(Op::kAdd, make(Op::kMul, a, a), make(Op::kMul, b, b)));
      case Op::kExp: return make(Op::kMul, n, d(a));
      case Op::kLog: return make(Op::kDiv, d(a), a);
      case Op::kSqrt: return make(Op::kDiv, d(a), make(Op::kMul, constant(2.0), n));
      case Op::kAbs: return make(Op::kMul, make(Op::kSign, a), d(a));
      case Op::kTanh: return make(Op::kMul, make(Op::kSub, one(), make(Op::kMul, n, n)), d(a));
      case Op::kSinh: return make(Op::kMul, make(Op::kCosh, a), d(a));
      case Op::kCosh: return make(Op::kMul, make(Op::kSinh, a), d(a));
      case Op::kMin: return make(Op::kSelect, make(Op::kLe, a, b), d(a), d(b));
      case Op::kMax: return make(Op::kSelect, make(Op::kGe, a, b), d(a), d(b));
      case Op::kClip:  // follows the branch taken: v = max(x, lo); v > hi ? hi : v
        return make(Op::kSelect, make(Op::kGt, make(Op::kMax, a, b), c), d(c),
                    make(Op::kSelect, make(Op::kLt, a, b), d(b), d(a)));
      case Op::kHypot:
        return make(Op::kDiv, make(Op::kAdd, make(Op::kMul, a, d(a)), make(Op::kMul, b, d(b))), n);
      case Op::kSign: case Op::kFloor: case Op::kLt: case Op::kLe: case Op::kGt: case Op::kGe: case Op::kEq:
      case Op::kNe: case Op::kNot:
        return constant(0.0);
      case Op::kAnd: return make(Op::kSelect, a, d(b), d(a));
      case Op::kOr: return make(Op::kSelect, a, d(a), d(b));
      case Op::kSelect: return make(Op::kSelect, a, d(b), d(c));
      default: break;
    }
    return constant(kNaN);
  }

  std::size_t var_;
  std::unordered_map<const Node*, NodePtr> memo_;
};

// ---- printing ----
struct FnInfo {
  const char* name;
  Op op;
  int arity;  // -1: two or more (Python min/max)
};

const FnInfo kFunctions[] = {
    {"sin", Op::kSin, 1},       {"cos", Op::kCos, 1},         {"tan", Op::kTan, 1},
    {"asin", Op::kAsin, 1},     {"arcsin", Op::kAsin, 1},     {"acos", Op::kAcos, 1},
    {"arccos", Op::kAcos, 1},   {"atan", Op::kAtan, 1},       {"arctan", Op::kAtan, 1},
    {"atan2", Op::kAtan2, 2},   {"arctan2", Op::kAtan2, 2},   {"exp", Op::kExp, 1},
    {"log", Op::kLog, 1},       {"sqrt", Op::kSqrt, 1},       {"abs", Op::kAbs, 1},
    {"absolute", Op::kAbs, 1},  {"fabs", Op::kAbs, 1},        {"tanh", Op::kTanh, 1},
    {"sinh", Op::kSinh, 1},     {"cosh", Op::kCosh, 1},       {"min", Op::kMin, -1},
    {"max", Op::kMax, -1},      {"minimum", Op::kMin, 2},     {"maximum", Op::kMax, 2},
    {"fmin", Op::kMin, 2},      {"fmax", Op::kMax, 2},        {"clip", Op::kClip, 3},
    {"sign", Op::kSign, 1},     {"pow", Op::kPow, 2},         {"power", Op::kPow, 2},
    {"hypot", Op::kHypot, 2},   {"floor", Op::kFloor, 1},
};

const char* fn_name(Op op) {
  for (const FnInfo& f : kFunctions)
    if (f.op == op) return f.name;
  return "?";
}

std::string format_number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[40];
  for (int digits = 15; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

// Precedence levels, loosest first (Python).
enum Prec { kPIf = 0, kPOr, kPAnd, kPNot, kPCmp, kPAdd, kPMul, kPUnary, kPPow, kPAtom };

class Printer {
 public:
  explicit Printer(const std::vector<std::string>& vars) : vars_(vars) {}

  // Shared subexpressions are printed in full, so text can grow much faster than the expression's size
  // (derivatives of deep towers); beyond this many characters to_string() throws.
  static constexpr std::size_t kMaxText = 1 << 20;

  std::string print(const NodePtr& n, int need) {
    int prec = kPAtom;
    std::string s = body(n, &prec);
    if (s.size() > kMaxText)
      throw InputError("expression text longer than " + std::to_string(kMaxText) +
                       " characters (shared subexpressions are written out in full)");
    return prec < need ? "(" + s + ")" : s;
  }

 private:
  std::string bin(const NodePtr& n, const char* op, int p, int lneed, int rneed, int* prec) {
    *prec = p;
    return print(n->a, lneed) + " " + op + " " + print(n->b, rneed);
  }

  std::string body(const NodePtr& n, int* prec) {
    switch (n->op) {
      case Op::kConst: {
        std::string s = format_number(n->value);
        *prec = s[0] == '-' ? kPUnary : kPAtom;
        return s;
      }
      case Op::kVar: return vars_[n->var];
      case Op::kNeg: *prec = kPUnary; return "-" + print(n->a, kPUnary);
      case Op::kAdd: return bin(n, "+", kPAdd, kPAdd, kPMul, prec);
      case Op::kSub: return bin(n, "-", kPAdd, kPAdd, kPMul, prec);
      case Op::kMul: return bin(n, "*", kPMul, kPMul, kPUnary, prec);
      case Op::kDiv: return bin(n, "/", kPMul, kPMul, kPUnary, prec);
      case Op::kPow: return bin(n, "**", kPPow, kPAtom, kPUnary, prec);
      case Op::kLt: return bin(n, "<", kPCmp, kPAdd, kPAdd, prec);
      case Op::kLe: return bin(n, "<=", kPCmp, kPAdd, kPAdd, prec);
      case Op::kGt: return bin(n, ">", kPCmp, kPAdd, kPAdd, prec);
      case Op::kGe: return bin(n, ">=", kPCmp, kPAdd, kPAdd, prec);
      case Op::kEq: return bin(n, "==", kPCmp, kPAdd, kPAdd, prec);
      case Op::kNe: return bin(n, "!=", kPCmp, kPAdd, kPAdd, prec);
      case Op::kAnd: return bin(n, "and", kPAnd, kPAnd, kPNot, prec);
      case Op::kOr: return bin(n, "or", kPOr, kPOr, kPAnd, prec);
      case Op::kNot: *prec = kPNot; return "not " + print(n->a, kPNot);
      case Op::kSelect:
        *prec = kPIf;
        return print(n->b, kPOr) + " if " + print(n->a, kPOr) + " else " + print(n->c, kPIf);
      default: {
        std::string s = std::string(fn_name(n->op)) + "(" + print(n->a, kPIf);
        if (n->b) s += ", " + print(n->b, kPIf);
        if (n->c) s += ", " + print(n->c, kPIf);
        return s + ")";
      }
    }
  }

  const std::vector<std::string>& vars_;
};

// ---- explaining a non-finite value ----
// Descends from a non-finite node along its non-finite operands (for a select, its condition or the branch it
// takes) to the operation where the non-finite value arises from finite operands. Memoized: trees share nodes.
class Explainer {
 public:
  Explainer(const std::vector<std::string>& vars, const double* values) : vars_(vars), values_(values) {}

  double value(const NodePtr& n) {
    if (const auto it = memo_.find(n.get()); it != memo_.end()) return it->second;
    double v = 0.0;
    if (n->op == Op::kConst) v = n->value;
    else if (n->op == Op::kVar) v = values_[n->var];
    else v = apply(n->op, value(n->a), n->b ? value(n->b) : 0.0, n->c ? value(n->c) : 0.0);
    memo_[n.get()] = v;
    return v;
  }

  std::string explain(const NodePtr& n) {
    for (const NodePtr& operand : culprits(n))
      if (!std::isfinite(value(operand))) return explain(operand);
    std::string operands;
    for (const NodePtr* o : {&n->a, &n->b, &n->c})
      if (*o && (*o)->op != Op::kConst)
        operands += (operands.empty() ? "" : ", ") + text(*o) + " = " + format_number(value(*o));
    return text(n) + " = " + format_number(value(n)) + ": " + reason(n) + (operands.empty() ? "" : " (" + operands + ")");
  }

 private:
  // The operands whose values reach n's value.
  std::vector<NodePtr> culprits(const NodePtr& n) {
    if (n->op == Op::kSelect) {
      const double c = value(n->a);
      if (std::isnan(c)) return {n->a};
      return {c != 0.0 ? n->b : n->c};
    }
    std::vector<NodePtr> out;
    for (const NodePtr* o : {&n->a, &n->b, &n->c})
      if (*o) out.push_back(*o);
    return out;
  }

  std::string reason(const NodePtr& n) {
    const double x = n->a ? value(n->a) : 0.0, y = n->b ? value(n->b) : 0.0;
    switch (n->op) {
      case Op::kConst: return "the constant " + format_number(n->value);
      case Op::kVar: return "the variable itself is not finite";
      case Op::kDiv: return y == 0.0 ? "division by zero" : "overflow";
      case Op::kLog: return x == 0.0 ? "log of 0" : (x < 0.0 ? "log of a negative number" : "overflow");
      case Op::kSqrt: return "square root of a negative number";
      case Op::kPow:
        if (x == 0.0 && y < 0.0) return "0 to a negative power";
        if (x < 0.0 && y != std::floor(y)) return "a negative number to a non-integer power";
        return "overflow";
      case Op::kAsin: case Op::kAcos: return std::string(fn_name(n->op)) + " of a number outside [-1, 1]";
      default: return "overflow beyond 1.8e308";
    }
  }

  // Expression text for messages, cut short when long.
  std::string text(const NodePtr& n) const {
    std::string s = Printer(vars_).print(n, 0);
    return s.size() <= 120 ? s : s.substr(0, 117) + "...";
  }

  const std::vector<std::string>& vars_;
  const double* values_;
  std::unordered_map<const Node*, double> memo_;
};

// ---- lowering the AST ----
struct LowerError {
  int line, column;
  std::string message;
};

class Lowerer {
 public:
  explicit Lowerer(const std::vector<std::string>& vars) : vars_(vars) {}

  NodePtr lower(const Expr& e) {
    switch (e.kind) {
      case ExprKind::kNumber: return constant(e.number);
      case ExprKind::kBool: return constant(e.flag ? 1.0 : 0.0);
      case ExprKind::kName: return name(e, e.text, e.text);
      case ExprKind::kAttribute: {
        std::string prefix;
        if (!module_prefix(e, &prefix))
          fail(e, "expected a variable, constant or function, found attribute access \"." + e.text + "\"");
        return constant_named(e, e.text, prefix + e.text);
      }
      case ExprKind::kNeg: return make(Op::kNeg, lower(*e.items[0]));
      case ExprKind::kPos: return lower(*e.items[0]);
      case ExprKind::kNot: return make(Op::kNot, lower(*e.items[0]));
      case ExprKind::kBinary: return binary(e);
      case ExprKind::kCompare: {
        NodePtr result;
        NodePtr left = lower(*e.items[0]);
        for (std::size_t k = 0; k < e.cmp.size(); ++k) {
          NodePtr right = lower(*e.items[k + 1]);
          static const Op kOps[] = {Op::kLt, Op::kLe, Op::kGt, Op::kGe, Op::kEq, Op::kNe};
          NodePtr c = make(kOps[static_cast<int>(e.cmp[k])], left, right);
          result = result ? make(Op::kAnd, result, c) : c;
          left = right;
        }
        return result;
      }
      case ExprKind::kAnd: case ExprKind::kOr: {
        NodePtr r = lower(*e.items[0]);
        for (std::size_t k = 1; k < e.items.size(); ++k)
          r = make(e.kind == ExprKind::kAnd ? Op::kAnd : Op::kOr, r, lower(*e.items[k]));
        return r;
      }
      case ExprKind::kIfElse:
        return make(Op::kSelect, lower(*e.items[1]), lower(*e.items[0]), lower(*e.items[2]));
      case ExprKind::kCall: return call(e);
      case ExprKind::kString: fail(e, "expected a real-valued expression, found a string");
      case ExprKind::kNone: fail(e, "expected a real-valued expression, found None");
      case ExprKind::kList: fail(e, "expected a real-valued expression, found a list");
      case ExprKind::kTuple: fail(e, "expected a real-valued expression, found a tuple");
      case ExprKind::kDict: fail(e, "expected a real-valued expression, found a dict");
      case ExprKind::kSubscript: fail(e, "expected a real-valued expression, found an indexing \"[...]\" (variables are scalars)");
      case ExprKind::kSlice: fail(e, "expected a real-valued expression, found a slice");
    }
    fail(e, "expected a real-valued expression");
  }

 private:
  [[noreturn]] static void fail(const Expr& e, std::string message) {
    throw LowerError{e.line, e.column, std::move(message)};
  }

  static bool module_prefix(const Expr& attr, std::string* prefix) {
    const Expr& obj = *attr.items[0];
    if (obj.kind != ExprKind::kName) return false;
    if (obj.text != "np" && obj.text != "numpy" && obj.text != "math") return false;
    *prefix = obj.text + ".";
    return true;
  }

  NodePtr name(const Expr& e, const std::string& n, const std::string& shown) {
    for (std::size_t i = 0; i < vars_.size(); ++i)
      if (vars_[i] == n) return variable(i);
    for (const FnInfo& f : kFunctions)
      if (n == f.name) fail(e, "expected a value, found the function \"" + shown + "\" without a call");
    return constant_named(e, n, shown);
  }

  NodePtr constant_named(const Expr& e, const std::string& n, const std::string& shown) {
    if (n == "pi") return constant(M_PI);
    if (n == "e") return constant(M_E);
    if (n == "inf") return constant(std::numeric_limits<double>::infinity());
    if (n == "nan") return constant(kNaN);
    for (const FnInfo& f : kFunctions)
      if (n == f.name) fail(e, "expected a value, found the function \"" + shown + "\" without a call");
    if (shown != n) fail(e, "unknown constant \"" + shown + "\"; known: pi, e, inf, nan");
    const std::string hint = did_you_mean(n, vars_);
    fail(e, "unknown variable \"" + n + "\"" + (hint.empty() ? "" : "; " + hint) +
                "; known: " + (vars_.empty() ? "none" : join_names(vars_)));
  }

  NodePtr binary(const Expr& e) {
    NodePtr a = lower(*e.items[0]);
    NodePtr b = lower(*e.items[1]);
    switch (e.binop) {
      case BinOp::kAdd: return make(Op::kAdd, a, b);
      case BinOp::kSub: return make(Op::kSub, a, b);
      case BinOp::kMul: return make(Op::kMul, a, b);
      case BinOp::kDiv: return make(Op::kDiv, a, b);
      case BinOp::kPow: return make(Op::kPow, a, b);
      case BinOp::kFloorDiv: return make(Op::kFloor, make(Op::kDiv, a, b));
      case BinOp::kMod:  // Python: a - b * floor(a / b), sign of the divisor
        return make(Op::kSub, a, make(Op::kMul, b, make(Op::kFloor, make(Op::kDiv, a, b))));
      case BinOp::kMatMul: break;
    }
    fail(e, "expected a scalar operator, found \"@\" (matrix product of scalars)");
  }

  NodePtr call(const Expr& e) {
    const Expr& callee = *e.items[0];
    std::string fname, shown;
    if (callee.kind == ExprKind::kName) {
      fname = shown = callee.text;
      for (const auto& v : vars_)
        if (v == fname) fail(callee, "expected a function, found the variable \"" + fname + "\" called with (...)");
    } else if (callee.kind == ExprKind::kAttribute && module_prefix(callee, &shown)) {
      fname = callee.text;
      shown += fname;
    } else {
      fail(callee, "expected a function name such as sin or np.sin before \"(\"");
    }
    const FnInfo* info = nullptr;
    for (const FnInfo& f : kFunctions)
      if (fname == f.name) info = &f;
    if (!info) {
      std::vector<std::string> known;
      for (const FnInfo& f : kFunctions) known.push_back(f.name);
      const std::string hint = did_you_mean(fname, known);
      fail(callee, "unknown function \"" + shown + "\"" + (hint.empty() ? "" : "; " + hint) + "; known: " +
                       join_names(known));
    }
    if (!e.keywords.empty()) fail(callee, shown + " takes no keyword arguments, found \"" + e.keywords[0] + "=\"");
    const int n = static_cast<int>(e.items.size()) - 1;
    if (info->arity >= 0 && n != info->arity)
      fail(callee, shown + " expects " + std::to_string(info->arity) + " argument" + (info->arity == 1 ? "" : "s") +
                       ", found " + std::to_string(n));
    if (info->arity < 0 && n < 2)
      fail(callee, shown + " expects at least 2 arguments, found " + std::to_string(n));
    std::vector<NodePtr> args;
    for (int k = 0; k < n; ++k) args.push_back(lower(*e.items[k + 1]));
    if (info->arity < 0) {
      NodePtr r = args[0];
      for (int k = 1; k < n; ++k) r = make(info->op, r, args[k]);
      return r;
    }
    return make(info->op, args[0], n > 1 ? args[1] : nullptr, n > 2 ? args[2] : nullptr);
  }

  const std::vector<std::string>& vars_;
};

bool is_identifier(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  return true;
}

}  // namespace

// ---- compilation to the register program ----
Program compile(const std::vector<NodePtr>& roots) {
  // Unique nodes (hash-consed by operation and operand ids) in post-order.
  struct Unique {
    Op op;
    double value;
    std::size_t var;
    int a, b, c;
  };
  std::vector<Unique> nodes;
  std::map<std::tuple<int, std::uint64_t, std::size_t, int, int, int>, int> index;
  std::unordered_map<const Node*, int> memo;
  // Iterative post-order walk (no recursion on deep trees).
  auto intern = [&](const NodePtr& root) {
    std::vector<std::pair<const Node*, int>> stack{{root.get(), 0}};
    while (!stack.empty()) {
      auto& [n, state] = stack.back();
      if (memo.count(n)) {
        stack.pop_back();
        continue;
      }
      const Node* kids[3] = {n->a.get(), n->b.get(), n->c.get()};
      if (state < 3) {
        const Node* k = kids[state++];
        if (k && !memo.count(k)) stack.push_back({k, 0});
        continue;
      }
      int ids[3] = {0, 0, 0};
      for (int k = 0; k < 3; ++k) ids[k] = kids[k] ? memo.at(kids[k]) : -1;
      std::uint64_t bits = 0;
      std::memcpy(&bits, &n->value, sizeof bits);
      auto key = std::make_tuple(static_cast<int>(n->op), n->op == Op::kConst ? bits : 0,
                                 n->op == Op::kVar ? n->var : 0, ids[0], ids[1], ids[2]);
      auto it = index.find(key);
      int id;
      if (it != index.end()) {
        id = it->second;
      } else {
        id = static_cast<int>(nodes.size());
        nodes.push_back({n->op, n->value, n->var, ids[0], ids[1], ids[2]});
        index.emplace(key, id);
      }
      memo.emplace(n, id);
      stack.pop_back();
    }
    return memo.at(root.get());
  };
  std::vector<int> root_ids;
  for (const auto& r : roots) root_ids.push_back(intern(r));

  const int count = static_cast<int>(nodes.size());
  // Immediate operands: a constant operand of + - * / ** is folded into the instruction.
  // k_slot[i] = which operand slot (0 = a, 1 = b) of node i is an immediate, or -1.
  std::vector<int> k_slot(count, -1);
  auto is_k = [&](int id) { return id >= 0 && nodes[id].op == Op::kConst; };
  for (int i = 0; i < count; ++i) {
    const Unique& u = nodes[i];
    switch (u.op) {
      case Op::kAdd: case Op::kSub: case Op::kMul: case Op::kDiv: case Op::kPow:
        if (is_k(u.b)) k_slot[i] = 1;
        else if (is_k(u.a)) k_slot[i] = 0;
        break;
      default: break;
    }
  }
  std::vector<char> needs_reg(count, 0);
  for (int id : root_ids) needs_reg[id] = 1;
  std::vector<int> last_use(count, -1);
  for (int i = 0; i < count; ++i) {
    const int kids[3] = {nodes[i].a, nodes[i].b, nodes[i].c};
    for (int k = 0; k < 3; ++k) {
      if (kids[k] < 0 || k == k_slot[i]) continue;
      last_use[kids[k]] = i;
      needs_reg[kids[k]] = 1;
    }
  }
  for (int i = 0; i < count; ++i) last_use[i] = std::max(last_use[i], i);
  std::vector<std::vector<std::size_t>> outputs_of(count);
  for (std::size_t k = 0; k < root_ids.size(); ++k) outputs_of[root_ids[k]].push_back(k);

  Program p;
  p.outputs = roots.size();
  std::vector<int> reg(count, -1);
  std::vector<std::uint16_t> free_regs;
  std::size_t used = 0;
  for (int i = 0; i < count; ++i) {
    const Unique& u = nodes[i];
    if (!needs_reg[i]) continue;  // a constant living only as immediates
    Instr in{static_cast<std::uint8_t>(u.op), 0, 0, 0, 0, u.value};
    if (u.op == Op::kVar) {
      if (u.var > 0xffff) throw InputError("expression: more than 65535 variables");
      in.a = static_cast<std::uint16_t>(u.var);
    }
    int kids[3] = {u.a, u.b, u.c};
    if (k_slot[i] >= 0) {
      const double imm = nodes[kids[k_slot[i]]].value;
      const int other = kids[1 - k_slot[i]];
      Op op = u.op;
      const bool right = k_slot[i] == 1;
      switch (u.op) {
        case Op::kAdd: op = Op::kAddK; break;
        case Op::kMul: op = Op::kMulK; break;
        case Op::kSub: op = right ? Op::kSubK : Op::kKSub; break;
        case Op::kDiv: op = right ? Op::kDivK : Op::kKDiv; break;
        case Op::kPow: op = right ? (imm == 2.0 ? Op::kSquare : Op::kPowK) : Op::kKPow; break;
        default: break;
      }
      in.op = static_cast<std::uint8_t>(op);
      in.imm = imm;
      kids[0] = other;
      kids[1] = kids[2] = -1;
    }
    std::uint16_t* slots[3] = {&in.a, &in.b, &in.c};
    for (int k = 0; k < 3; ++k)
      if (kids[k] >= 0) *slots[k] = static_cast<std::uint16_t>(reg[kids[k]]);
    for (int k = 0; k < 3; ++k) {  // operands whose last use is here free their registers before dst is chosen
      if (kids[k] >= 0 && last_use[kids[k]] == i && reg[kids[k]] >= 0) {
        free_regs.push_back(static_cast<std::uint16_t>(reg[kids[k]]));
        reg[kids[k]] = -2;  // freed (a repeated operand is freed once)
      }
    }
    if (!free_regs.empty()) {
      reg[i] = free_regs.back();
      free_regs.pop_back();
    } else {
      if (used >= Expression::kMaxRegisters)
        throw InputError("expression too large: it needs more than " + std::to_string(Expression::kMaxRegisters) +
                         " intermediate values at once");
      reg[i] = static_cast<int>(used++);
    }
    in.dst = static_cast<std::uint16_t>(reg[i]);
    p.code.push_back(in);
    for (std::size_t k : outputs_of[i]) {
      if (k > 0xffff) throw InputError("expression set: more than 65535 outputs");
      Instr st{static_cast<std::uint8_t>(Op::kStore), static_cast<std::uint16_t>(k), in.dst, 0, 0, 0.0};
      p.code.push_back(st);
    }
    if (last_use[i] == i) {
      free_regs.push_back(in.dst);
      reg[i] = -2;
    }
  }
  return p;
}

void Program::run(const double* values, double* out) const {
  double r[Expression::kMaxRegisters];
  for (const Instr& in : code) {
    switch (static_cast<Op>(in.op)) {
      case Op::kConst: r[in.dst] = in.imm; break;
      case Op::kVar: r[in.dst] = values[in.a]; break;
      case Op::kStore: out[in.dst] = r[in.a]; break;
      case Op::kAddK: r[in.dst] = r[in.a] + in.imm; break;
      case Op::kSubK: r[in.dst] = r[in.a] - in.imm; break;
      case Op::kKSub: r[in.dst] = in.imm - r[in.a]; break;
      case Op::kMulK: r[in.dst] = r[in.a] * in.imm; break;
      case Op::kDivK: r[in.dst] = r[in.a] / in.imm; break;
      case Op::kKDiv: r[in.dst] = in.imm / r[in.a]; break;
      case Op::kPowK: r[in.dst] = std::pow(r[in.a], in.imm); break;
      case Op::kKPow: r[in.dst] = std::pow(in.imm, r[in.a]); break;
      case Op::kSquare: r[in.dst] = r[in.a] * r[in.a]; break;
      case Op::kNeg: r[in.dst] = -r[in.a]; break;
      case Op::kAdd: r[in.dst] = r[in.a] + r[in.b]; break;
      case Op::kSub: r[in.dst] = r[in.a] - r[in.b]; break;
      case Op::kMul: r[in.dst] = r[in.a] * r[in.b]; break;
      case Op::kDiv: r[in.dst] = r[in.a] / r[in.b]; break;
      case Op::kSin: r[in.dst] = std::sin(r[in.a]); break;
      case Op::kCos: r[in.dst] = std::cos(r[in.a]); break;
      default: r[in.dst] = apply(static_cast<Op>(in.op), r[in.a], r[in.b], r[in.c]); break;
    }
  }
}

}  // namespace detail

// ---- Expression ----
Expression::Expression() : Expression(detail::constant(0.0), std::make_shared<const std::vector<std::string>>()) {}

Expression::Expression(detail::NodePtr root, std::shared_ptr<const std::vector<std::string>> variables)
    : root_(std::move(root)), variables_(std::move(variables)), program_(detail::compile({root_})) {}

Expression Expression::parse(const std::string& text, const std::vector<std::string>& variables,
                             const std::string& where) {
  const bool multiline = text.find('\n') != std::string::npos;
  auto location = [&](int line, int column) {
    return where + ": " + (multiline ? "line " + std::to_string(line) + ", " : std::string()) + "column " +
           std::to_string(column) + ": ";
  };
  for (std::size_t i = 0; i < variables.size(); ++i) {
    if (!detail::is_identifier(variables[i]))
      throw InputError(where + ": variable " + std::to_string(i) + " \"" + variables[i] +
                       "\" is not a valid name (letters, digits, _; not starting with a digit)");
    for (std::size_t j = 0; j < i; ++j)
      if (variables[j] == variables[i])
        throw InputError(where + ": variable \"" + variables[i] + "\" is listed twice");
  }
  ExprPtr ast;
  try {
    ast = parse_expression(text, where);
  } catch (const LangError& e) {
    throw InputError(location(e.line(), e.column()) + e.detail());
  }
  detail::NodePtr root;
  try {
    root = detail::Lowerer(variables).lower(*ast);
  } catch (const detail::LowerError& e) {
    throw InputError(location(e.line, e.column) + e.message);
  }
  try {
    return Expression(std::move(root), std::make_shared<const std::vector<std::string>>(variables));
  } catch (const InputError& e) {
    throw InputError(where + ": " + e.what());
  }
}

Expression Expression::constant(double value, const std::vector<std::string>& variables) {
  return Expression(detail::constant(value), std::make_shared<const std::vector<std::string>>(variables));
}

double Expression::eval(const double* values) const {
  double out = 0.0;
  program_.run(values, &out);
  return out;
}

Expression Expression::derivative(std::size_t variable) const {
  if (variable >= variables_->size())
    throw InputError("Expression::derivative: variable index " + std::to_string(variable) + " out of range; the " +
                     "expression has " + std::to_string(variables_->size()) + " variables");
  detail::Differentiator d(variable);
  return Expression(d.d(root_), variables_);
}

std::string Expression::to_string() const { return detail::Printer(*variables_).print(root_, 0); }

std::string Expression::explain_nonfinite(const double* values) const {
  detail::Explainer ex(*variables_, values);
  return std::isfinite(ex.value(root_)) ? std::string() : ex.explain(root_);
}

bool Expression::depends_on(std::size_t variable) const {
  for (const detail::Instr& in : program_.code)
    if (static_cast<detail::Op>(in.op) == detail::Op::kVar && in.a == variable) return true;
  return false;
}

bool Expression::is_constant() const { return root_->op == detail::Op::kConst; }

// ---- ExpressionSet ----
void ExpressionSet::add(Expression e) {
  if (!expressions_.empty() && e.variables() != expressions_.front().variables()) {
    auto join = [](const std::vector<std::string>& v) {
      std::string s;
      for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
      return "[" + s + "]";
    };
    throw InputError("ExpressionSet::add: expression " + std::to_string(expressions_.size()) +
                     " has variables " + join(e.variables()) + ", expected the set's variables " +
                     join(expressions_.front().variables()));
  }
  expressions_.push_back(std::move(e));
  std::atomic_store(&program_, std::shared_ptr<const detail::Program>());
}

std::shared_ptr<const detail::Program> ExpressionSet::program() const {
  std::shared_ptr<const detail::Program> p = std::atomic_load(&program_);
  if (!p) {
    std::vector<detail::NodePtr> roots;
    for (const auto& x : expressions_) roots.push_back(x.root_);
    p = std::make_shared<const detail::Program>(detail::compile(roots));
    std::atomic_store(&program_, p);
  }
  return p;
}

void ExpressionSet::compile() const { program(); }

void ExpressionSet::eval(const double* values, double* out) const { program()->run(values, out); }

const std::vector<std::string>& ExpressionSet::variables() const {
  static const std::vector<std::string> kEmpty;
  return expressions_.empty() ? kEmpty : expressions_.front().variables();
}

}  // namespace mcv::lang
