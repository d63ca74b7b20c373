#pragma once
// Static checks of a parsed design block, run by compile() before anything executes.
//
// Checked, each with a LangError naming line, column, what was expected and what was found:
//  - imports: only `import numpy [as X]` and `import math [as X]`;
//  - structure: return only inside a def, no nested defs;
//  - names: every name read is defined where it is read (top level: assigned earlier, a def, a
//    CompileOptions::globals entry, a Builtins constant or function, a library function, a module); inside a def
//    a local must be assigned on every path before it is read; unknown names come with a "did you mean";
//    attributes of modules (np.foo) must exist, attributes of undefined objects are reported on the object;
//  - purity: inside a def, element/slice assignment (and v op= ...) to a name that is not local is rejected;
//  - calls: argument counts and keyword names of defs and of native functions;
//  - shapes, where known: the checker evaluates what follows from literals alone (np.array([...]),
//    np.zeros((2, 3)), eye(n) with a literal n, ...) and tracks the shapes of arrays whose contents are not
//    known; an operation that must fail on those shapes when it is reached (@ with mismatched inner sizes, broadcasting of
//    incompatible shapes, a literal index out of range, assigning a 3-vector into a 2-slot slice,
//    np.concatenate of mismatched blocks) is reported with the same message the evaluator would give.
// Everything the checker cannot decide is left to the evaluator, which checks it again at run time.

#include <map>
#include <set>
#include <string>

#include "lang/ast.h"
#include "lang/evaluator.h"

namespace mcv::lang {

struct CheckResult {
  std::map<const Stmt*, std::set<std::string>> locals;  // per def: params, assigned names, loop variables
  std::map<std::string, std::string> modules;           // alias -> "numpy" | "math" (np, numpy, math built in)
};

CheckResult check(const Module& module, const Builtins& builtins, const CompileOptions& options);

}  // namespace mcv::lang
