#include "lang/parser.h"

#include <cmath>
#include <set>

#include "lang/lang_error.h"
#include "lang/lexer.h"

namespace mcv::lang {

const char* to_text(BinOp op) {
  switch (op) {
    case BinOp::kAdd: return "+";
    case BinOp::kSub: return "-";
    case BinOp::kMul: return "*";
    case BinOp::kDiv: return "/";
    case BinOp::kFloorDiv: return "//";
    case BinOp::kMod: return "%";
    case BinOp::kPow: return "**";
    case BinOp::kMatMul: return "@";
  }
  return "?";
}

const char* to_text(CmpOp op) {
  switch (op) {
    case CmpOp::kLt: return "<";
    case CmpOp::kLe: return "<=";
    case CmpOp::kGt: return ">";
    case CmpOp::kGe: return ">=";
    case CmpOp::kEq: return "==";
    case CmpOp::kNe: return "!=";
  }
  return "?";
}

namespace {

const std::set<std::string>& keywords() {
  static const std::set<std::string> k = {
      "and",    "as",     "assert", "async",  "await", "break", "class",  "continue", "def",   "del",
      "elif",   "else",   "except", "False",  "finally", "for", "from",   "global",   "if",    "import",
      "in",     "is",     "lambda", "None",   "nonlocal", "not", "or",    "pass",     "raise", "return",
      "True",   "try",    "while",  "with",   "yield"};
  return k;
}

// What to write instead of a Python construct the language leaves out.
std::string unsupported_hint(const std::string& kw) {
  if (kw == "while") return "while loops are not allowed (evaluation must be bounded); use \"for i in range(N)\" with a literal N";
  if (kw == "global" || kw == "nonlocal") return "functions are pure and cannot write globals; return the value instead";
  if (kw == "lambda") return "lambda is not allowed; write a def";
  if (kw == "class") return "classes are not allowed; use templates from the catalogue and def functions";
  if (kw == "from") return "only \"import numpy as np\" and \"import math\" are accepted";
  if (kw == "try" || kw == "except" || kw == "finally" || kw == "raise" || kw == "assert")
    return "exceptions are not part of the language; compute a value on every path";
  if (kw == "break" || kw == "continue") return "loops run their full literal range; use if inside the loop";
  if (kw == "yield" || kw == "async" || kw == "await") return "generators and coroutines are not allowed";
  if (kw == "with") return "with blocks are not allowed (no I/O)";
  if (kw == "del") return "del is not allowed; assign a new value instead";
  if (kw == "is" || kw == "in") return "use == or != to compare values";
  return "";
}

class Parser {
 public:
  Parser(std::vector<Token> toks, const std::string& step, int max_depth)
      : t_(std::move(toks)), step_(step), max_depth_(max_depth) {}

  ExprPtr whole_expression() {
    if (peek().kind == Tok::kEnd) fail(peek(), "an expression");
    ExprPtr e = expr();
    if (peek().kind != Tok::kEnd) fail(peek(), "an operator or the end of the expression");
    return e;
  }

  Module module() {
    Module m;
    m.step = step_;
    while (peek().kind != Tok::kEnd) {
      if (peek().kind == Tok::kNewline) {
        next();
        continue;
      }
      statement(m.body);
    }
    return m;
  }

 private:
  // ---- token helpers ----
  const Token& peek(std::size_t k = 0) const { return t_[std::min(i_ + k, t_.size() - 1)]; }
  const Token& next() {
    const Token& t = t_[i_];
    if (i_ + 1 < t_.size()) ++i_;
    return t;
  }
  bool is_op(const char* op, std::size_t k = 0) const { return peek(k).kind == Tok::kOp && peek(k).text == op; }
  bool is_kw(const char* kw, std::size_t k = 0) const { return peek(k).kind == Tok::kName && peek(k).text == kw; }
  bool accept_op(const char* op) {
    if (!is_op(op)) return false;
    next();
    return true;
  }
  bool accept_kw(const char* kw) {
    if (!is_kw(kw)) return false;
    next();
    return true;
  }
  const Token& expect_op(const char* op, const std::string& what = "") {
    if (!is_op(op)) fail(peek(), what.empty() ? std::string("\"") + op + "\"" : what);
    return next();
  }
  [[noreturn]] void fail(const Token& at, const std::string& expected, const std::string& hint = "") const {
    std::string h = hint;
    if (h.empty() && at.kind == Tok::kName) h = unsupported_hint(at.text);
    throw LangError(step_, at.line, at.column, expected, describe(at), h);
  }
  std::string name_token(const std::string& what) {
    const Token& t = peek();
    if (t.kind != Tok::kName || keywords().count(t.text)) fail(t, what);
    return next().text;
  }

  struct DepthGuard {
    Parser* p;
    explicit DepthGuard(Parser* parser) : p(parser) {
      if (++p->depth_ > kMaxNesting)
        p->fail(p->peek(), "at most " + std::to_string(kMaxNesting) + " levels of nesting",
                "split the expression into named intermediate values");
    }
    ~DepthGuard() { --p->depth_; }
  };

  static ExprPtr node(ExprKind k, const Token& at) {
    auto e = std::make_unique<Expr>();
    e->kind = k;
    e->line = at.line;
    e->column = at.column;
    return e;
  }

  // ---- statements ----
  void statement(std::vector<StmtPtr>& out) {
    DepthGuard guard(this);
    const Token& t = peek();
    if (t.kind == Tok::kIndent) fail(t, "a statement at the indentation of the enclosing block");
    if (t.kind == Tok::kName) {
      if (t.text == "def") return out.push_back(def_stmt());
      if (t.text == "if") return out.push_back(if_stmt());
      if (t.text == "for") return out.push_back(for_stmt());
    }
    simple_line(out);
  }

  // simple (';' simple)* NEWLINE
  void simple_line(std::vector<StmtPtr>& out) {
    out.push_back(simple());
    while (accept_op(";")) {
      if (peek().kind == Tok::kNewline) break;
      out.push_back(simple());
    }
    if (peek().kind != Tok::kNewline && peek().kind != Tok::kEnd) fail(peek(), "the end of the statement");
    if (peek().kind == Tok::kNewline) next();
  }

  StmtPtr make_stmt(StmtKind k, const Token& at) {
    auto s = std::make_unique<Stmt>();
    s->kind = k;
    s->line = at.line;
    s->column = at.column;
    return s;
  }

  StmtPtr simple() {
    const Token& t = peek();
    if (t.kind == Tok::kName) {
      if (t.text == "return") {
        auto s = make_stmt(StmtKind::kReturn, next());
        if (peek().kind != Tok::kNewline && peek().kind != Tok::kEnd && !is_op(";")) s->value = expr_list();
        return s;
      }
      if (t.text == "pass") return make_stmt(StmtKind::kPass, next());
      if (t.text == "import") return import_stmt();
      if (t.text != "True" && t.text != "False" && t.text != "None" && t.text != "not" && keywords().count(t.text))
        fail(t, "a statement (assignment, def, if, for, return or import)");
    }
    const Token& start = peek();
    ExprPtr lhs = expr_list();
    if (peek().kind == Tok::kOp) {
      const std::string op = peek().text;
      if (op == "=") {
        auto s = make_stmt(StmtKind::kAssign, start);
        check_target(*lhs, true);
        s->targets.push_back(std::move(lhs));
        next();
        ExprPtr rhs = expr_list();
        while (is_op("=")) {  // chained a = b = value
          check_target(*rhs, true);
          s->targets.push_back(std::move(rhs));
          next();
          rhs = expr_list();
        }
        s->value = std::move(rhs);
        return s;
      }
      static const std::pair<const char*, BinOp> kAug[] = {
          {"+=", BinOp::kAdd}, {"-=", BinOp::kSub}, {"*=", BinOp::kMul}, {"/=", BinOp::kDiv},
          {"//=", BinOp::kFloorDiv}, {"%=", BinOp::kMod}, {"**=", BinOp::kPow}, {"@=", BinOp::kMatMul}};
      for (const auto& [text, bop] : kAug) {
        if (op == text) {
          auto s = make_stmt(StmtKind::kAugAssign, start);
          check_target(*lhs, false);
          s->targets.push_back(std::move(lhs));
          s->binop = bop;
          next();
          s->value = expr();
          return s;
        }
      }
    }
    if (lhs->kind == ExprKind::kString) return make_stmt(StmtKind::kPass, start);  // docstring
    // `xs.append(v)` on a name: the one mutating call designers write; it means xs = xs + [v].
    if (lhs->kind == ExprKind::kCall && lhs->items[0]->kind == ExprKind::kAttribute &&
        lhs->items[0]->text == "append" && lhs->items[0]->items[0]->kind == ExprKind::kName &&
        lhs->items.size() == 2 && lhs->keywords.empty() &&
        (peek().kind == Tok::kNewline || peek().kind == Tok::kEnd || is_op(";"))) {
      auto s = make_stmt(StmtKind::kAugAssign, start);
      Expr& call = *lhs;
      ExprPtr list = node(ExprKind::kList, start);
      list->line = call.items[1]->line;
      list->column = call.items[1]->column;
      list->items.push_back(std::move(call.items[1]));
      s->targets.push_back(std::move(call.items[0]->items[0]));
      s->binop = BinOp::kAdd;
      s->value = std::move(list);
      return s;
    }
    if (peek().kind != Tok::kNewline && peek().kind != Tok::kEnd && !is_op(";"))
      fail(peek(), "\"=\" or the end of the statement");
    throw LangError(step_, start.line, start.column, "an assignment \"name = ...\"",
                    "an expression whose value would be discarded",
                    lhs->kind == ExprKind::kCall ? "calls have no side effects here (no I/O such as print)" : "");
  }

  void check_target(const Expr& e, bool allow_tuple) {
    if (e.kind == ExprKind::kName) {
      if (keywords().count(e.text)) throw LangError(step_, e.line, e.column, "a name to assign to", "\"" + e.text + "\"");
      return;
    }
    if (e.kind == ExprKind::kSubscript) {
      for (std::size_t k = 1; k < e.items.size(); ++k) {
        const Expr& idx = *e.items[k];
        if (idx.kind == ExprKind::kSlice && idx.items[2])
          throw LangError(step_, idx.line, idx.column, "a slice without step in an assignment target",
                          "a slice with a step");
      }
      return;
    }
    if (allow_tuple && (e.kind == ExprKind::kTuple || e.kind == ExprKind::kList)) {
      for (const auto& it : e.items) {
        if (it->kind != ExprKind::kName)
          throw LangError(step_, it->line, it->column, "a name in an unpacking assignment", "an expression");
      }
      return;
    }
    throw LangError(step_, e.line, e.column, "a name or an element/slice v[i] to assign to", "an expression");
  }

  StmtPtr import_stmt() {
    auto s = make_stmt(StmtKind::kImport, next());
    std::string mod = name_token("a module name");
    while (accept_op(".")) mod += "." + name_token("a module name");
    s->name = mod;
    s->alias = mod;
    if (accept_kw("as")) s->alias = name_token("a name after \"as\"");
    if (is_op(",")) fail(peek(), "one module per import statement");
    return s;
  }

  // ':' then either an indented block or simple statements on the same line.
  std::vector<StmtPtr> suite() {
    expect_op(":", "\":\" to open the block");
    std::vector<StmtPtr> body;
    if (peek().kind != Tok::kNewline) {
      simple_line(body);
      return body;
    }
    next();
    if (peek().kind != Tok::kIndent) fail(peek(), "an indented block");
    next();
    while (peek().kind != Tok::kDedent && peek().kind != Tok::kEnd) {
      if (peek().kind == Tok::kNewline) {
        next();
        continue;
      }
      statement(body);
    }
    if (peek().kind == Tok::kDedent) next();
    return body;
  }

  StmtPtr def_stmt() {
    auto s = make_stmt(StmtKind::kDef, next());
    s->name = name_token("a function name");
    expect_op("(", "\"(\" after the function name");
    while (!is_op(")")) {
      if (is_op("*") || is_op("**")) fail(peek(), "a parameter name", "*args and **kwargs are not allowed");
      std::string p = name_token("a parameter name");
      for (const auto& q : s->params)
        if (q == p) fail(t_[i_ - 1], "distinct parameter names");
      s->params.push_back(p);
      if (accept_op(":")) expr();  // annotation, ignored
      if (accept_op("=")) {
        s->defaults.push_back(expr());
      } else if (!s->defaults.empty()) {
        fail(t_[i_ - 1], "a default value (parameters after one with a default need one too)");
      }
      if (!accept_op(",")) break;
    }
    expect_op(")", "\",\" or \")\" in the parameter list");
    if (accept_op("->")) expr();  // return annotation, ignored
    s->body = suite();
    return s;
  }

  StmtPtr if_stmt() {
    auto s = make_stmt(StmtKind::kIf, next());
    s->value = expr();
    s->body = suite();
    if (is_kw("elif")) {
      s->orelse.push_back(if_stmt());
    } else if (accept_kw("else")) {
      s->orelse = suite();
    }
    return s;
  }

  long long int_literal(const std::string& what) {
    bool neg = accept_op("-");
    const Token& t = peek();
    if (t.kind != Tok::kNumber || t.number != std::floor(t.number) || std::fabs(t.number) > 1e9 ||
        t.text.find_first_of(".eE") != std::string::npos)
      fail(t, what, "the loop bound must be written as a number so that evaluation cost is known");
    next();
    const long long v = static_cast<long long>(t.number);
    return neg ? -v : v;
  }

  StmtPtr for_stmt() {
    auto s = make_stmt(StmtKind::kFor, next());
    s->name = name_token("a loop variable name");
    if (!accept_kw("in")) fail(peek(), "\"in\"");
    if (!is_kw("range")) fail(peek(), "range(N) with a literal N", "only \"for i in range(N)\" loops are allowed");
    next();
    expect_op("(", "\"(\" after range");
    std::vector<long long> args;
    args.push_back(int_literal("an integer literal"));
    while (accept_op(",")) args.push_back(int_literal("an integer literal"));
    if (args.size() > 3) fail(t_[i_ - 1], "at most 3 arguments of range");
    expect_op(")", "\")\" closing range(");
    if (args.size() == 1) {
      s->range_stop = args[0];
    } else {
      s->range_start = args[0];
      s->range_stop = args[1];
      if (args.size() == 3) s->range_step = args[2];
    }
    if (s->range_step == 0) fail(t_[i_ - 1], "a non-zero range step", "a step of 0");
    s->body = suite();
    return s;
  }

  // ---- expressions ----
  // expr (',' expr)* [','] -> a tuple if there is a comma
  ExprPtr expr_list() {
    const Token& start = peek();
    ExprPtr first = expr();
    if (!is_op(",")) return first;
    ExprPtr tup = node(ExprKind::kTuple, start);
    tup->items.push_back(std::move(first));
    while (accept_op(",")) {
      if (ends_expr_list()) break;
      tup->items.push_back(expr());
    }
    return tup;
  }
  bool ends_expr_list() const {
    const Token& t = peek();
    return t.kind == Tok::kNewline || t.kind == Tok::kEnd || is_op("=") || is_op(")") || is_op(";");
  }

  ExprPtr expr() {
    const bool outermost = expr_nesting_ == 0;
    ++expr_nesting_;
    ExprPtr e = expr_body();
    --expr_nesting_;
    if (outermost) check_tree_depth(*e);
    return e;
  }

  // Iterative, so that the check itself cannot overflow the stack.
  void check_tree_depth(const Expr& root) const {
    std::vector<std::pair<const Expr*, int>> stack{{&root, 1}};
    while (!stack.empty()) {
      auto [e, d] = stack.back();
      stack.pop_back();
      if (d > max_depth_)
        throw LangError(step_, e->line, e->column, "an expression at most " + std::to_string(max_depth_) +
                                                       " operations deep", "a deeper expression",
                        "split it into named intermediate values");
      for (const auto& c : e->items)
        if (c) stack.push_back({c.get(), d + 1});
      for (const auto& c : e->kwargs)
        if (c) stack.push_back({c.get(), d + 1});
    }
  }

  ExprPtr expr_body() {
    DepthGuard guard(this);
    ExprPtr e = or_test();
    if (is_kw("if")) {
      const Token& at = next();
      ExprPtr c = or_test();
      if (!accept_kw("else")) fail(peek(), "\"else\" in the conditional expression \"a if c else b\"");
      ExprPtr other = expr();
      ExprPtr n = node(ExprKind::kIfElse, at);
      n->line = e->line;
      n->column = e->column;
      n->items.push_back(std::move(e));
      n->items.push_back(std::move(c));
      n->items.push_back(std::move(other));
      return n;
    }
    return e;
  }

  ExprPtr bool_chain(ExprKind kind, const char* kw, ExprPtr (Parser::*sub)()) {
    ExprPtr first = (this->*sub)();
    if (!is_kw(kw)) return first;
    ExprPtr n = node(kind, peek());
    n->line = first->line;
    n->column = first->column;
    n->items.push_back(std::move(first));
    while (accept_kw(kw)) n->items.push_back((this->*sub)());
    return n;
  }
  ExprPtr or_test() { return bool_chain(ExprKind::kOr, "or", &Parser::and_test); }
  ExprPtr and_test() { return bool_chain(ExprKind::kAnd, "and", &Parser::not_test); }

  ExprPtr not_test() {
    if (is_kw("not")) {
      DepthGuard guard(this);
      const Token& at = next();
      ExprPtr n = node(ExprKind::kNot, at);
      n->items.push_back(not_test());
      return n;
    }
    return comparison();
  }

  bool cmp_op(CmpOp* op) const {
    if (peek().kind != Tok::kOp) return false;
    const std::string& s = peek().text;
    if (s == "<") *op = CmpOp::kLt;
    else if (s == "<=") *op = CmpOp::kLe;
    else if (s == ">") *op = CmpOp::kGt;
    else if (s == ">=") *op = CmpOp::kGe;
    else if (s == "==") *op = CmpOp::kEq;
    else if (s == "!=") *op = CmpOp::kNe;
    else return false;
    return true;
  }

  ExprPtr comparison() {
    ExprPtr first = arith();
    CmpOp op;
    if (is_kw("is") || is_kw("in") || (is_kw("not") && is_kw("in", 1))) fail(peek(), "an operator");
    if (!cmp_op(&op)) return first;
    ExprPtr n = node(ExprKind::kCompare, peek());
    n->line = first->line;
    n->column = first->column;
    n->items.push_back(std::move(first));
    while (cmp_op(&op)) {
      next();
      n->cmp.push_back(op);
      n->items.push_back(arith());
    }
    return n;
  }

  ExprPtr binary(ExprPtr lhs, BinOp op, ExprPtr rhs, const Token& at) {
    ExprPtr n = node(ExprKind::kBinary, at);
    n->line = lhs->line;
    n->column = lhs->column;
    n->binop = op;
    n->items.push_back(std::move(lhs));
    n->items.push_back(std::move(rhs));
    return n;
  }

  ExprPtr arith() {
    ExprPtr e = term();
    while (is_op("+") || is_op("-")) {
      const Token& at = next();
      e = binary(std::move(e), at.text == "+" ? BinOp::kAdd : BinOp::kSub, term(), at);
    }
    return e;
  }

  ExprPtr term() {
    ExprPtr e = factor();
    while (true) {
      BinOp op;
      if (is_op("*")) op = BinOp::kMul;
      else if (is_op("/")) op = BinOp::kDiv;
      else if (is_op("//")) op = BinOp::kFloorDiv;
      else if (is_op("%")) op = BinOp::kMod;
      else if (is_op("@")) op = BinOp::kMatMul;
      else return e;
      const Token& at = next();
      e = binary(std::move(e), op, factor(), at);
    }
  }

  ExprPtr factor() {
    if (is_op("-") || is_op("+")) {
      DepthGuard guard(this);
      const Token& at = next();
      ExprPtr n = node(at.text == "-" ? ExprKind::kNeg : ExprKind::kPos, at);
      n->items.push_back(factor());
      return n;
    }
    return power();
  }

  ExprPtr power() {
    ExprPtr base = primary();
    if (is_op("**")) {
      DepthGuard guard(this);
      const Token& at = next();
      return binary(std::move(base), BinOp::kPow, factor(), at);
    }
    return base;
  }

  ExprPtr primary() {
    ExprPtr e = atom();
    int trailers = 0;
    while (true) {
      if (++trailers > kMaxNesting) fail(peek(), "at most " + std::to_string(kMaxNesting) + " calls, indexings and attributes in a row");
      if (is_op("(")) {
        const Token& at = next();
        ExprPtr c = node(ExprKind::kCall, at);
        c->line = e->line;
        c->column = e->column;
        c->items.push_back(std::move(e));
        call_args(*c);
        e = std::move(c);
      } else if (is_op("[")) {
        const Token& at = next();
        ExprPtr s = node(ExprKind::kSubscript, at);
        s->line = e->line;
        s->column = e->column;
        s->items.push_back(std::move(e));
        if (is_op("]")) fail(peek(), "an index");
        while (true) {
          s->items.push_back(subscript_item());
          if (!accept_op(",")) break;
          if (is_op("]")) break;
        }
        expect_op("]", "\",\" or \"]\" in the index");
        e = std::move(s);
      } else if (is_op(".")) {
        next();
        ExprPtr a = node(ExprKind::kAttribute, peek());
        a->line = e->line;
        a->column = e->column;
        a->text = name_token("an attribute name after \".\"");
        a->items.push_back(std::move(e));
        e = std::move(a);
      } else {
        return e;
      }
    }
  }

  void call_args(Expr& c) {
    while (!is_op(")")) {
      if (is_op("*") || is_op("**")) fail(peek(), "an argument", "argument unpacking is not allowed");
      if (peek().kind == Tok::kName && is_op("=", 1)) {
        std::string kw = name_token("a keyword argument name");
        for (const auto& k : c.keywords)
          if (k == kw) fail(t_[i_ - 1], "distinct keyword arguments");
        next();
        c.keywords.push_back(kw);
        c.kwargs.push_back(expr());
      } else {
        if (!c.keywords.empty()) fail(peek(), "a keyword argument (positional arguments come first)");
        c.items.push_back(expr());
      }
      if (!accept_op(",")) break;
    }
    expect_op(")", "\",\" or \")\" in the argument list");
  }

  ExprPtr subscript_item() {
    const Token& start = peek();
    ExprPtr lo;
    if (!is_op(":")) {
      lo = expr();
      if (!is_op(":")) return lo;
    }
    ExprPtr s = node(ExprKind::kSlice, start);
    next();  // ':'
    ExprPtr hi, step;
    if (!is_op(":") && !is_op("]") && !is_op(",")) hi = expr();
    if (accept_op(":")) {
      if (!is_op("]") && !is_op(",")) step = expr();
    }
    s->items.push_back(std::move(lo));
    s->items.push_back(std::move(hi));
    s->items.push_back(std::move(step));
    return s;
  }

  ExprPtr atom() {
    const Token& t = peek();
    switch (t.kind) {
      case Tok::kNumber: {
        next();
        ExprPtr n = node(ExprKind::kNumber, t);
        n->number = t.number;
        n->text = t.text;
        return n;
      }
      case Tok::kString: {
        ExprPtr n = node(ExprKind::kString, t);
        while (peek().kind == Tok::kString) n->text += next().text;  // implicit concatenation
        return n;
      }
      case Tok::kName: {
        if (t.text == "True" || t.text == "False") {
          next();
          ExprPtr n = node(ExprKind::kBool, t);
          n->flag = t.text == "True";
          return n;
        }
        if (t.text == "None") {
          next();
          return node(ExprKind::kNone, t);
        }
        if (keywords().count(t.text)) fail(t, "an expression");
        next();
        ExprPtr n = node(ExprKind::kName, t);
        n->text = t.text;
        return n;
      }
      case Tok::kOp: {
        if (t.text == "(") {
          next();
          if (accept_op(")")) return node(ExprKind::kTuple, t);
          ExprPtr first = expr();
          if (accept_op(")")) return first;
          ExprPtr tup = node(ExprKind::kTuple, t);
          tup->items.push_back(std::move(first));
          while (accept_op(",")) {
            if (is_op(")")) break;
            tup->items.push_back(expr());
          }
          expect_op(")", "\",\" or \")\"");
          return tup;
        }
        if (t.text == "[") {
          next();
          ExprPtr list = node(ExprKind::kList, t);
          while (!is_op("]")) {
            list->items.push_back(expr());
            if (is_kw("for")) fail(peek(), "\",\" or \"]\"", "list comprehensions are not allowed; use a for loop");
            if (!accept_op(",")) break;
          }
          expect_op("]", "\",\" or \"]\" in the list");
          return list;
        }
        if (t.text == "{") {
          next();
          ExprPtr d = node(ExprKind::kDict, t);
          while (!is_op("}")) {
            d->items.push_back(expr());
            expect_op(":", "\":\" between a dict key and its value");
            d->items.push_back(expr());
            if (!accept_op(",")) break;
          }
          expect_op("}", "\",\" or \"}\" in the dict");
          return d;
        }
        break;
      }
      default: break;
    }
    fail(t, "an expression");
  }

  std::vector<Token> t_;
  const std::string& step_;
  int max_depth_;
  std::size_t i_ = 0;
  int depth_ = 0;
  int expr_nesting_ = 0;
};

}  // namespace

ExprPtr parse_expression(const std::string& text, const std::string& step, int max_depth) {
  return Parser(tokenize(text, LexMode::kExpression, step), step, max_depth).whole_expression();
}

Module parse_module(const std::string& source, const std::string& step, int max_depth) {
  return Parser(tokenize(source, LexMode::kModule, step), step, max_depth).module();
}

}  // namespace mcv::lang
