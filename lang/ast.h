#pragma once
// Abstract syntax tree of the design language.
//
// Produced by the parser (parser.h), read by the static checker (checker.h), the evaluator (evaluator.h) and the
// expression compiler (expression.h). Every node carries the 1-based line and column of its first token, so each
// later error can point at the source. Trees are immutable after parsing and owned through unique_ptr.

#include <memory>
#include <string>
#include <vector>

namespace mcv::lang {

enum class BinOp { kAdd, kSub, kMul, kDiv, kFloorDiv, kMod, kPow, kMatMul };
enum class CmpOp { kLt, kLe, kGt, kGe, kEq, kNe };

const char* to_text(BinOp op);
const char* to_text(CmpOp op);

enum class ExprKind {
  kNumber,     // number
  kBool,       // flag
  kString,     // text
  kNone,       // None
  kName,       // text = identifier
  kList,       // items = elements                      [a, b]
  kTuple,      // items = elements                      (a, b) or a, b
  kDict,       // items = k0, v0, k1, v1, ...           {"a": 1}
  kNeg,        // items[0]                              -a
  kPos,        // items[0]                              +a
  kNot,        // items[0]                              not a
  kBinary,     // binop, items[0], items[1]
  kCompare,    // items[0] cmp[0] items[1] cmp[1] items[2] ... (Python chaining)
  kAnd,        // items (two or more), left to right, short-circuit
  kOr,         // items (two or more), left to right, short-circuit
  kIfElse,     // items = {then, condition, otherwise}  a if c else b
  kCall,       // items[0] = callee, items[1..] = positional args; keywords/kwargs parallel
  kAttribute,  // items[0] = object, text = attribute name
  kSubscript,  // items[0] = object, items[1..] = index items (each an expression or a kSlice)
  kSlice,      // items = {lo, hi, step}, any may be null   a:b:c
};

struct Expr;
using ExprPtr = std::unique_ptr<Expr>;

struct Expr {
  ExprKind kind = ExprKind::kNone;
  int line = 1;
  int column = 1;
  double number = 0.0;
  bool flag = false;
  std::string text;
  BinOp binop = BinOp::kAdd;
  std::vector<CmpOp> cmp;
  std::vector<ExprPtr> items;
  std::vector<std::string> keywords;  // kCall: keyword argument names
  std::vector<ExprPtr> kwargs;        // kCall: keyword argument values, parallel to keywords
};

enum class StmtKind {
  kAssign,   // targets[0] = value; a target is a kName, kSubscript or a kTuple of names (unpacking)
  kAugAssign,// targets[0] binop= value
  kIf,       // value = condition, body, orelse (an elif is a single kIf in orelse)
  kFor,      // name in range(start, stop, step): literal integer bounds
  kDef,      // def name(params): body
  kReturn,   // value (may be null: return None)
  kImport,   // import numpy as np / import math: name = module, alias = bound name
  kPass,     // pass, or a bare string (docstring)
};

struct Stmt;
using StmtPtr = std::unique_ptr<Stmt>;

struct Stmt {
  StmtKind kind = StmtKind::kPass;
  int line = 1;
  int column = 1;
  std::vector<ExprPtr> targets;
  ExprPtr value;
  BinOp binop = BinOp::kAdd;
  std::string name;
  std::string alias;
  std::vector<std::string> params;
  std::vector<ExprPtr> defaults;  // kDef: default values of the last defaults.size() params
  long long range_start = 0, range_stop = 0, range_step = 1;
  std::vector<StmtPtr> body;
  std::vector<StmtPtr> orelse;
};

// A parsed design block.
struct Module {
  std::string step;
  std::vector<StmtPtr> body;
};

}  // namespace mcv::lang
