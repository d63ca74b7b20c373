#pragma once
// Run-time values of the design language.
//
// A Value is one of:
//   None; bool; number (float64; integer-valued numbers serve as indices and sizes); string;
//   array: a numpy-style float64 array with ndim 1 (shape (n,)) or 2 (shape (r, c)), 1-D and 2-D kept apart as in
//          numpy (a (3,) vector is not a (3, 1) matrix);
//   list: a Python list or tuple of values;
//   dict: string keys to values, optionally read-only (measurement dicts handed to converters);
//   object: an opaque handle supplied by the caller (template instances, enum values), with attribute access;
//   function: a def of a compiled program, or a native function of the Builtins.
// Values have value semantics: assignment copies (containers share storage until written, copy-on-write), so a
// function can never change a value its caller still sees. Everything is immutable once shared across threads.

#include <Eigen/Dense>
#include <algorithm>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/suggest.h"

namespace mcv::lang {

class Value;
struct FunctionDef;  // evaluator.h

// Base of caller-defined objects (template instances, enum values). Implement attribute() for `obj.name` access.
class Object {
 public:
  virtual ~Object() = default;
  // Type name shown in messages, e.g. "LQR" or "ControlMode".
  virtual std::string type_name() const = 0;
  // The attribute `name`, or nullopt when there is none (the evaluator then reports attribute_names()).
  virtual std::optional<Value> attribute(const std::string& name) const;
  virtual std::vector<std::string> attribute_names() const { return {}; }
  // Text of the object in messages and in str() of designs, e.g. "ControlMode.FORCE".
  virtual std::string repr() const { return "<" + type_name() + ">"; }
};

// A simple enum value usable as an Object: `ControlMode.FORCE`.
class EnumValue : public Object {
 public:
  EnumValue(std::string type, std::string name) : type_(std::move(type)), name_(std::move(name)) {}
  std::string type_name() const override { return type_; }
  std::string repr() const override { return type_ + "." + name_; }
  const std::string& name() const { return name_; }

 private:
  std::string type_;
  std::string name_;
};

// Arguments of a native call, and how a native function reports a bad argument: throw ArgumentError; the
// evaluator adds step, line and column of the call.
struct ArgumentError {
  std::string expected;
  std::string found;
  std::string hint;
};

struct CallArgs;
using NativeFn = std::function<Value(const CallArgs&)>;

// A function implemented in C++. Before fn runs, the evaluator matches arguments: a keyword naming one of
// `params` fills that positional slot (Python style); then at least min_args and (unless max_args is -1) at most
// max_args positional values must be present, and every other keyword must be listed in `keywords`. So fn may
// read positional[i] for i < min_args without checking.
struct NativeFunction {
  std::string name;                   // as designers write it, e.g. "np.zeros" or "LQR"
  int min_args = 0;                   // required positional slots
  int max_args = -1;                  // positional slots in total; -1: unbounded (variadic)
  std::vector<std::string> params;    // names of the positional slots, for keywords that fill them
  std::vector<std::string> keywords;  // keyword-only names
  NativeFn fn;
};

class Value {
 public:
  enum class Kind { kNone, kBool, kNumber, kString, kArray, kList, kDict, kObject, kFunction };
  using List = std::vector<Value>;
  using Dict = std::map<std::string, Value>;

  Value() = default;
  static Value none() { return Value(); }
  static Value boolean(bool b);
  static Value number(double x);
  static Value string(std::string s);
  // 1-D array (shape (n,)).
  static Value vector(const Eigen::VectorXd& v);
  // 2-D array (shape (r, c)).
  static Value matrix(const Eigen::MatrixXd& m);
  static Value list(List items);
  static Value dict(Dict entries, bool read_only = false);
  static Value object(std::shared_ptr<const Object> o);
  static Value function(std::shared_ptr<const FunctionDef> f);
  static Value native(std::shared_ptr<const NativeFunction> f);

  Kind kind() const { return kind_; }
  bool is_none() const { return kind_ == Kind::kNone; }
  bool is_bool() const { return kind_ == Kind::kBool; }
  bool is_number() const { return kind_ == Kind::kNumber; }
  // Numbers and booleans (a bool is 0 or 1 in arithmetic, as in Python).
  bool is_scalar() const { return kind_ == Kind::kNumber || kind_ == Kind::kBool; }
  bool is_string() const { return kind_ == Kind::kString; }
  bool is_array() const { return kind_ == Kind::kArray; }
  bool is_list() const { return kind_ == Kind::kList; }
  bool is_dict() const { return kind_ == Kind::kDict; }
  bool is_object() const { return kind_ == Kind::kObject; }
  bool is_callable() const { return kind_ == Kind::kFunction || native_ != nullptr; }

  bool as_bool() const { return flag_; }
  double as_number() const { return kind_ == Kind::kBool ? (flag_ ? 1.0 : 0.0) : number_; }
  const std::string& as_string() const { return *string_; }
  // Array data: 1-D arrays are stored as an n x 1 column; ndim() tells them apart from (n, 1) matrices.
  const Eigen::MatrixXd& array() const { return *array_; }
  Eigen::MatrixXd& mutable_array();
  int ndim() const { return ndim_; }
  const List& as_list() const { return *list_; }
  List& mutable_list();
  const Dict& as_dict() const { return *dict_; }
  Dict& mutable_dict();
  bool read_only() const { return read_only_; }
  // Depth of list/dict nesting (0 for everything else; [[1]] has 2). Kept as an upper bound of the depth at
  // construction and raised by raise_nesting() when an element is replaced; the evaluator bounds it so that
  // recursive passes over values (copy, print, destroy) have bounded stack use.
  int nesting() const { return nesting_; }
  void raise_nesting(int n) { nesting_ = std::max(nesting_, n); }
  const std::shared_ptr<const Object>& as_object() const { return object_; }
  const std::shared_ptr<const FunctionDef>& as_function() const { return function_; }
  const std::shared_ptr<const NativeFunction>& as_native() const { return native_; }

  // Number of elements of an array (rows for 1-D, rows*cols for 2-D).
  Eigen::Index size() const { return array_ ? array_->size() : 0; }
  // Array shape as numpy prints it: "(3,)" or "(2, 3)".
  std::string shape_text() const;
  // How the value reads in an error message: "a number (0.5)", "a vector of shape (3,)", "a string \"abc\"",
  // "a dict with keys \"a\", \"b\"", "None", "a LQR object".
  std::string describe() const;
  // Python-like text: 0.5, [1.0, 2.0], {"a": 1.0}, "text", None, True.
  std::string repr() const;

  // Conversions for callers (throw ArgumentError with `what` naming the argument when the value does not fit).
  // A number, a bool, or an array with one element.
  double to_number(const std::string& what) const;
  // A 1-D array, a list of numbers, a number (length 1), or a 2-D array with one row or one column.
  Eigen::VectorXd to_vector(const std::string& what) const;
  // A 2-D array, a list of equal-length lists of numbers, a 1-D array (one row), or a number (1 x 1).
  Eigen::MatrixXd to_matrix(const std::string& what) const;

 private:
  Kind kind_ = Kind::kNone;
  bool flag_ = false;
  bool read_only_ = false;
  int ndim_ = 0;
  int nesting_ = 0;
  double number_ = 0.0;
  std::shared_ptr<const std::string> string_;
  std::shared_ptr<Eigen::MatrixXd> array_;
  std::shared_ptr<List> list_;
  std::shared_ptr<Dict> dict_;
  std::shared_ptr<const Object> object_;
  std::shared_ptr<const FunctionDef> function_;
  std::shared_ptr<const NativeFunction> native_;
};

struct CallArgs {
  std::vector<Value> positional;
  std::vector<std::pair<std::string, Value>> keywords;
  // The keyword `name`, or null when absent.
  const Value* keyword(const std::string& name) const;
  // positional[i], else keyword `name`, else null.
  const Value* get(std::size_t i, const std::string& name) const;
};

// "did you mean" suggestions: mcv::did_you_mean (core/suggest.h), found from this namespace.
// Formats a number for messages and repr: shortest text that round-trips ("0.1", "3", "1e-06").
std::string format_number(double x);

}  // namespace mcv::lang
