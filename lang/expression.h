#pragma once
// Real-valued expressions over named scalar variables, for verification specs (dynamics right-hand sides,
// controllers, safety indices written as strings) and anything else that needs a fast scalar formula.
//
// Syntax: the design language's expression syntax (Python): + - * / ** (right-associative, binds tighter than
// unary minus: -x**2 == -(x**2)), // and % (Python floor semantics), unary - and +, parentheses, numbers (1, 1.5,
// 1e-3), comparisons < <= > >= == != (chained as in Python: a < b < c), and/or/not, `a if c else b`, True/False
// (1 and 0), and the functions
//   sin cos tan asin acos atan atan2(y, x) exp log sqrt abs tanh sinh cosh sign floor
//   min(a, b, ...) max(a, b, ...) clip(x, lo, hi) pow(a, b) hypot(a, b)
// with numpy spellings arcsin arccos arctan arctan2 absolute fabs power maximum minimum fmin fmax, and the
// constants pi, e, inf, nan. `np.`, `numpy.` and `math.` prefixes are accepted (np.sin(x), math.pi). A variable
// shadows a constant of the same name.
//
// Semantics: IEEE double arithmetic (1/0 = inf, sqrt(-1) = nan, no exceptions). NaN propagates through every
// operation, including comparisons, min/max/clip, sign and the condition of `if`/and/or (a NaN condition gives
// NaN). Booleans are 1 and 0; a condition holds when it is non-zero.
//
// Derivatives are symbolic and simplified (constant folding; x+0, x*1, x*0, x**1, x**0, --x, selects with a
// constant condition or equal branches). Non-differentiable points follow one-sided conventions: d|x| = sign(x),
// d min(a,b) = (a <= b ? da : db), d max(a,b) = (a >= b ? da : db), d clip(x,lo,hi) follows the branch clip takes,
// d(a if c else b) = (da if c else db), comparisons, not, sign and floor have derivative 0. The simplification
// x*0 -> 0 means a derivative can be 0 where the original has a NaN factor.
//
// Evaluation runs a flat register program compiled once: common subexpressions shared, registers reused after
// their last use, a fixed-size array on the C++ stack, no recursion and no heap allocation per call. Expression
// and ExpressionSet are immutable after construction, so eval is safe from several threads at once. The same
// program evaluated over boxes gives sound interval enclosures (lang/interval.h).

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace mcv::lang {

namespace detail {
struct Node;
using NodePtr = std::shared_ptr<const Node>;

// One instruction of the register program: r[dst] = op(r[a], r[b], r[c]); kConst uses imm, kVar loads
// values[a], kStore writes out[dst] = r[a].
struct Instr {
  std::uint8_t op;
  std::uint16_t dst, a, b, c;
  double imm;
};

struct Program {
  std::vector<Instr> code;
  std::size_t outputs = 0;
  void run(const double* values, double* out) const;
};
Program compile(const std::vector<NodePtr>& roots);
}  // namespace detail

class Expression {
 public:
  // Upper bound on simultaneously live registers of a compiled program (each a double on the C++ stack);
  // parse and derivative throw InputError for larger expressions.
  static constexpr std::size_t kMaxRegisters = 2048;

  // The constant 0 over no variables.
  Expression();

  // Parses `text`; only names in `variables` (and the constants) may appear. Throws mcv::InputError whose message
  // starts with `where` and names the column (and the line when the text has several), what was expected and
  // what was found, e.g.
  //   spec.json: field "dynamics.x1": column 7: unknown variable "x4"; known: x1, x2, x3, u0
  //   spec.json: field "u": column 3: sin expects 1 argument, found 2
  // Variable names must be distinct identifiers. The expression tree may be at most kMaxExprDepthStandalone
  // (parser.h, 1000) operations deep; a sum of n terms is n deep.
  static Expression parse(const std::string& text, const std::vector<std::string>& variables,
                          const std::string& where);

  // The constant `value` over `variables`.
  static Expression constant(double value, const std::vector<std::string>& variables);

  // values[i] is variables()[i] (values must hold variables().size() doubles). No allocation; NaN propagates.
  double eval(const double* values) const;
  double eval(const std::vector<double>& values) const { return eval(values.data()); }

  // Why the value at `values` is not finite, for error messages: the operation where a non-finite value first
  // arises from finite operands (following the branch an `if` takes), with its operands, e.g.
  //   sqrt(p - 2) = nan: square root of a negative number (p - 2 = -1.5)
  //   1 / (v - 1) = inf: division by zero (v - 1 = 0)
  // "" when the value is finite. Walks the expression tree (recursion, allocation): for the failure path only.
  std::string explain_nonfinite(const double* values) const;

  // Symbolic d/d(variables()[variable]), simplified. Throws InputError when variable >= variables().size().
  Expression derivative(std::size_t variable) const;

  // Canonical text with minimal parentheses; parse(to_string(), variables()) evaluates identically and prints
  // the same text again. Numbers are printed with the fewest digits that round-trip. Shared subexpressions are
  // written out in full; throws InputError when the text would exceed 1 MiB (e.g. high derivatives of towers).
  std::string to_string() const;

  const std::vector<std::string>& variables() const { return *variables_; }

  // True when the expression's value can change with variables()[variable] (structural, after simplification).
  bool depends_on(std::size_t variable) const;

  // True when the expression is a constant (no variable occurs).
  bool is_constant() const;

  // The compiled register program, for other evaluators of it (lang/interval.h); one output.
  const detail::Program& program() const { return program_; }

 private:
  friend class ExpressionSet;
  Expression(detail::NodePtr root, std::shared_ptr<const std::vector<std::string>> variables);

  detail::NodePtr root_;
  std::shared_ptr<const std::vector<std::string>> variables_;
  detail::Program program_;
};

// Several expressions over the same variables compiled into one program (common subexpressions shared across
// them), e.g. the right-hand sides of a dynamics model or the outputs of a controller.
class ExpressionSet {
 public:
  // Appends `e` as output size(). Every expression must have the same variable list as the first (names and
  // order); otherwise throws InputError naming both lists. Cheap: the joint program is compiled by the first
  // eval() after the last add() (or by compile()).
  void add(Expression e);

  // Compiles the joint program now (eval() does it on first use). Throws InputError when the set needs more
  // than Expression::kMaxRegisters live intermediate values.
  void compile() const;

  // out[k] = expression k at `values` (values[i] is variables()[i]); out must hold size() doubles.
  // No recursion; no allocation once compiled. Safe to call from several threads at once (a first call may
  // compile concurrently in each; all produce the same program).
  void eval(const double* values, double* out) const;

  std::size_t size() const { return expressions_.size(); }
  const Expression& operator[](std::size_t k) const { return expressions_[k]; }
  // The common variable list (empty before the first add).
  const std::vector<std::string>& variables() const;

 private:
  std::shared_ptr<const detail::Program> program() const;

  std::vector<Expression> expressions_;
  mutable std::shared_ptr<const detail::Program> program_;  // null until compiled; accessed atomically
};

}  // namespace mcv::lang
