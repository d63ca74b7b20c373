#pragma once
// The fixed function library of the design language: numpy (np.*), math (math.*) and Python builtins.
//
// Keys are qualified names: "numpy.zeros", "numpy.linalg.norm", "math.sqrt", "len". The numpy subset follows
// numpy semantics for float64 arrays of 1 or 2 dimensions (scalars broadcast; 1-D (n,) and 2-D (r, c) distinct):
//   array/asarray(x[, dtype]) zeros/ones(n | (r, c)) zeros_like ones_like eye/identity(n) diag(v | M)
//   concatenate(seq[, axis]) hstack vstack dot(a, b) matmul transpose(M) reshape(a, shape) linalg.norm(x)
//   linalg.inv(M) linalg.solve(A, b) cross(a, b) outer(a, b) clip(x, lo, hi) maximum minimum
//   sin cos tan arcsin arccos arctan arctan2 sinh cosh tanh sqrt exp log abs absolute fabs sign floor ceil
//   deg2rad rad2deg radians degrees sum mean any all, constants pi e inf nan
// math: sin cos tan asin acos atan atan2 sinh cosh tanh sqrt exp log fabs floor ceil hypot degrees radians
//   copysign isnan isfinite, constants pi e tau inf nan
// builtins: len min max abs float int round sum bool
// Every function checks its arguments and throws ArgumentError (the evaluator adds the location); no result
// has more than kMaxArrayElements elements.

#include <map>
#include <optional>
#include <string>

#include "lang/value.h"

namespace mcv::lang {

const std::map<std::string, NativeFunction>& library_functions();
// Designer-facing spelling of a library key: "numpy.zeros" -> "np.zeros".
std::string shown_name(const std::string& key);
const std::map<std::string, Value>& library_constants();

// Elementwise and matrix arithmetic shared by the evaluator's operators and the library.
// op is one of + - * / // % ** (BinOp); numpy broadcasting for arrays; lists of numbers are converted to
// arrays when the other operand is an array. Throws ArgumentError on incompatible shapes or types.
Value arithmetic(int binop, const Value& a, const Value& b);
// numpy matmul rules for 1-D/2-D operands; throws ArgumentError on scalars or mismatched inner sizes.
Value matmul(const Value& a, const Value& b);
// One evaluated index item of a subscript: an integer position, or a slice lo:hi:step (absent parts null).
struct IndexItem {
  bool is_slice = false;
  double index = 0;
  std::optional<double> lo, hi, step;
};
// container[items] with numpy rules for arrays (integers drop an axis, slices keep it, negative positions count
// from the end, at most ndim items), Python rules for lists (one item) and dicts (one string key; use key for
// dicts). Throws ArgumentError naming the axis, its size and the bad position.
Value index_read(const Value& container, const std::vector<IndexItem>& items, const Value* key = nullptr);
// container[items] = rhs. Arrays: rhs is a number (filled in) or has exactly the shape of the selection (a 1-D
// row may also fill every row of a 2-D selection). Lists: one integer. Dicts: a string key, not read-only.
void index_write(Value& container, const std::vector<IndexItem>& items, const Value* key, const Value& rhs);

// Python truth value: False, 0, None, "", [], {} are false; an array is true when its single element is non-zero
// (more than one element: ArgumentError, ambiguous, as in numpy); objects and functions are true.
bool truthy(const Value& v);
// Python comparison of two values (op is a CmpOp). Numbers (and bools) compare numerically, strings
// lexicographically, None equals None; == and != between other kinds compare identity of kind and content for
// strings and numbers and are otherwise False / True; arrays compare elementwise (result: array of 0/1).
// Ordering between incompatible kinds throws ArgumentError.
Value compare(int cmpop, const Value& a, const Value& b);
// The array form of `v` (numpy.asarray): arrays as they are, numbers as 0-d (returned unchanged), lists as 1-D or
// 2-D arrays. Throws ArgumentError for anything else or ragged lists.
Value as_array(const Value& v, const std::string& what);

}  // namespace mcv::lang
