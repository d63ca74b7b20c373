#pragma once
// Compiling and running design blocks.
//
//   Builtins b;                       // template constructors and enum values from the registry (caller's)
//   b.functions["LQR"] = {...};       // NativeFunction: name, arity, keywords, fn
//   b.constants["ControlMode.FORCE"] = Value::object(...);
//   CompileOptions opts;
//   opts.globals = {"A", "B"};                                                  // defined by earlier blocks
//   Program p = compile(source, "task_converter", b, opts);                     // parse + static checks
//   Environment env = run(p, Environment{});                                    // top-level statements
//   Value u = call(p, env, "task_converter", {Value::dict(measurements, true)});
//
// Name resolution, innermost first: function locals (a name assigned anywhere in a def is local to it, as in
// Python), the globals of the Environment, Builtins::constants, Builtins::functions, the Python builtins (len,
// min, max, abs, float, int, round, sum) and the modules np/numpy and math (always available; `import numpy as
// np` and `import math` are accepted as no-ops, `import numpy as xp` adds an alias, every other import is
// rejected). Dotted names rooted at a name that is not a variable (np.linalg.norm, ControlMode.FORCE) are looked
// up as one qualified name: numpy and math functions and constants, then Builtins with the dotted key.
//
// Purity: functions cannot write globals (`global` is rejected; assigning a name inside a def makes a local;
// element or slice assignment to a global array, list or dict inside a def is rejected by the checker), values
// are copied on assignment, and measurement dicts passed as read-only dicts cannot be modified. There is no I/O.
// Unlike Python, `b = a; b[0] = 1` leaves `a` unchanged (value semantics; no aliasing between names).
//
// Bounded cost: every expression node and loop iteration costs one step, array and list results one step per 64
// elements, and heavy work is charged before it is done (a @ b: one step per 64 multiply-adds; np.linalg.inv and
// solve: (elements)^1.5 / 64); a call or run exceeding Limits::max_steps stops with a LangError, as does a call
// depth above Limits::max_call_depth. Arrays, lists and strings are bounded by kMaxArrayElements, list/dict
// nesting by kMaxValueNesting.
//
// Every error is a LangError naming the step, line, column, what was expected and what was found.

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "lang/ast.h"
#include "lang/lang_error.h"
#include "lang/value.h"

namespace mcv::lang {

inline constexpr long long kMaxArrayElements = 1000000;
inline constexpr int kMaxValueNesting = 32;  // lists and dicts nested at most this deep

struct Builtins {
  // Callable names (template constructors, helper functions). Keys may be dotted ("Templates.LQR").
  std::map<std::string, NativeFunction> functions;
  // Read-only named values (enum values, objects). Keys may be dotted ("ControlMode.FORCE").
  std::map<std::string, Value> constants;
};

struct Limits {
  long long max_steps = 1000000;  // per run() or call()
  int max_call_depth = 16;        // nested calls of defs (bounds the C++ stack as well)
};

struct CompileOptions {
  // Names the block may read that are defined elsewhere (earlier blocks, values the caller puts into the
  // Environment). Reading any other undefined name is a compile error.
  std::vector<std::string> globals;
  Limits limits;
};

// Globals of running code: names to values. run() adds the block's top-level names and defs.
struct Environment {
  std::map<std::string, Value> globals;
  const Value* find(const std::string& name) const {
    auto it = globals.find(name);
    return it == globals.end() ? nullptr : &it->second;
  }
};

namespace detail {
struct ProgramImpl;
}

// A compiled, statically checked design block. Immutable; cheap to copy (shared).
class Program {
 public:
  const std::string& step() const;
  const Module& module() const;
  // Names of the defs, in source order.
  std::vector<std::string> functions() const;
  // Parameter names of def `function`; throws InputError when there is no such def.
  std::vector<std::string> parameters(const std::string& function) const;
  // Names assigned at top level, in source order of their first assignment.
  std::vector<std::string> top_level_names() const;

 private:
  friend Program compile(const std::string&, const std::string&, const Builtins&, const CompileOptions&);
  friend Environment run(const Program&, Environment);
  friend Value call(const Program&, const Environment&, const std::string&, std::vector<Value>,
                    std::vector<std::pair<std::string, Value>>);
  std::shared_ptr<const detail::ProgramImpl> impl_;
};

// A def of a compiled program, as held by a function Value.
struct FunctionDef {
  std::shared_ptr<const detail::ProgramImpl> program;
  const Stmt* def = nullptr;
  std::vector<Value> defaults;  // values of the trailing defaults, evaluated when the def ran
};

// Parses and checks `source` (lexer.h, parser.h, checker.h). Throws LangError.
Program compile(const std::string& source, const std::string& step, const Builtins& builtins,
                const CompileOptions& options = {});

// Executes the top-level statements with `globals` as the global scope and returns it, extended by the
// block's assignments and defs. Throws LangError (a return at top level is rejected by the checker).
Environment run(const Program& program, Environment globals);

// Calls def `function` of `program` with `globals` as its global scope. Throws LangError (including for an
// unknown function, wrong arguments, and every run-time error inside).
Value call(const Program& program, const Environment& globals, const std::string& function,
           std::vector<Value> args, std::vector<std::pair<std::string, Value>> kwargs = {});

// Calls a function value (a def from any program, or a native) found e.g. in an Environment, with `globals` as
// the global scope of a def. Throws InputError when `function` is not callable, LangError otherwise.
Value call_value(const Value& function, const Environment& globals, std::vector<Value> args,
                 std::vector<std::pair<std::string, Value>> kwargs = {}, const Limits& limits = {});

}  // namespace mcv::lang
