#include "lang/checker.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "lang/builtins_numpy.h"

namespace mcv::lang {
namespace {

// Largest array the checker evaluates or tracks (bigger ones are left to run time).
constexpr Eigen::Index kMaxTracked = 4096;

// What the checker knows about a value: an exemplar with the right kind and shape; `exact` when its contents are
// known too (it follows from literals alone). Unknown values are absent.
struct Abs {
  Value v;
  bool exact = false;
};
using MaybeAbs = std::optional<Abs>;

bool trackable(const Value& v) {
  if (v.is_array()) return v.size() <= kMaxTracked;
  if (v.is_list()) {
    if (v.as_list().size() > static_cast<std::size_t>(kMaxTracked)) return false;
    for (const auto& x : v.as_list())
      if (!trackable(x)) return false;
    return true;
  }
  if (v.is_dict()) {
    for (const auto& [k, x] : v.as_dict())
      if (!trackable(x)) return false;
    return v.as_dict().size() <= static_cast<std::size_t>(kMaxTracked);
  }
  return v.is_scalar() || v.is_string() || v.is_none();
}

MaybeAbs known(Value v, bool exact) {
  if (!trackable(v)) return std::nullopt;
  return Abs{std::move(v), exact};
}

// Shape-only exemplar: same kind and shape, NaN contents.
Value blur(const Value& v) {
  if (v.is_scalar()) return Value::number(std::numeric_limits<double>::quiet_NaN());
  if (v.is_array()) {
    Eigen::MatrixXd m = Eigen::MatrixXd::Constant(v.array().rows(), v.array().cols(),
                                                  std::numeric_limits<double>::quiet_NaN());
    return v.ndim() == 1 ? Value::vector(m.col(0)) : Value::matrix(m);
  }
  if (v.is_list()) {
    Value::List items;
    for (const auto& x : v.as_list()) items.push_back(blur(x));
    return Value::list(std::move(items));
  }
  return v;
}

bool same_shape(const Value& a, const Value& b) {
  if (a.is_scalar() && b.is_scalar()) return true;
  if (a.is_array() && b.is_array())
    return a.ndim() == b.ndim() && a.array().rows() == b.array().rows() && a.array().cols() == b.array().cols();
  if (a.is_string() && b.is_string()) return true;
  return false;
}

MaybeAbs merge(const MaybeAbs& a, const MaybeAbs& b) {
  if (!a || !b) return std::nullopt;
  if (a->exact && b->exact && a->v.kind() == b->v.kind() && a->v.repr() == b->v.repr()) return a;
  if (same_shape(a->v, b->v)) return Abs{blur(a->v), false};
  return std::nullopt;
}

// Library functions whose non-exact (shape-only) arguments are pure data: evaluating them on NaN exemplars
// can only fail for reasons of kind and shape, which hold for every content.
bool data_only(const std::string& key) {
  static const std::set<std::string> kSet = {
      "numpy.array", "numpy.asarray", "numpy.concatenate", "numpy.hstack", "numpy.vstack", "numpy.dot",
      "numpy.matmul", "numpy.transpose", "numpy.outer", "numpy.cross", "numpy.clip", "numpy.maximum",
      "numpy.minimum", "numpy.arctan2", "numpy.hypot", "numpy.power", "numpy.zeros_like", "numpy.ones_like",
      "numpy.linalg.norm", "numpy.diag", "numpy.sin", "numpy.cos", "numpy.tan", "numpy.arcsin", "numpy.arccos",
      "numpy.arctan", "numpy.sinh", "numpy.cosh", "numpy.tanh", "numpy.sqrt", "numpy.exp", "numpy.log",
      "numpy.abs", "numpy.absolute", "numpy.fabs", "numpy.sign", "numpy.floor", "numpy.ceil", "numpy.deg2rad",
      "numpy.rad2deg", "numpy.radians", "numpy.degrees", "abs", "len"};
  return kSet.count(key) > 0;
}

struct Scope {
  const Stmt* def = nullptr;                     // the def being checked, or null at top level
  const std::set<std::string>* locals = nullptr;
  std::set<std::string> assigned;               // definitely assigned names
  std::map<std::string, Abs> values;            // what is known about them
  bool terminated = false;                      // every path has returned
};

std::string join_names(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

class Checker {
 public:
  Checker(const Module& m, const Builtins& b, const CompileOptions& o) : m_(m), b_(b), o_(o) {}

  CheckResult run() {
    r_.modules = {{"np", "numpy"}, {"numpy", "numpy"}, {"math", "math"}};
    collect_imports(m_.body);
    for (const auto& s : m_.body) count_top_level(*s);
    for (const auto& g : o_.globals) globals_.insert(g);
    Scope top;
    for (const auto& g : o_.globals) top.assigned.insert(g);
    block(m_.body, top);
    // Defs are checked after the top level, so that they see every global and the final value of globals
    // assigned exactly once.
    for (const Stmt* d : defs_) {
      Scope s;
      s.def = d;
      s.locals = &r_.locals.at(d);
      for (const auto& p : d->params) s.assigned.insert(p);
      for (const auto& [name, abs] : top.values)
        if (assign_count_[name] == 1 && !s.locals->count(name)) top_values_[name] = abs;
      block(d->body, s);
    }
    return std::move(r_);
  }

 private:
  [[noreturn]] void fail(int line, int col, const std::string& expected, const std::string& found,
                         const std::string& hint = "") const {
    throw LangError(m_.step, line, col, expected, found, hint);
  }
  [[noreturn]] void fail(const Expr& e, const std::string& expected, const std::string& found,
                         const std::string& hint = "") const {
    fail(e.line, e.column, expected, found, hint);
  }

  // ---- pre-passes ----
  void collect_imports(const std::vector<StmtPtr>& body) {
    for (const auto& s : body) {
      if (s->kind == StmtKind::kImport) {
        if (s->name != "numpy" && s->name != "math" && s->name != "numpy.linalg")
          fail(s->line, s->column, "\"import numpy as np\" or \"import math\"", "import " + s->name,
               "no other module is available (converters are pure and do no I/O)");
        if (s->alias == s->name && s->name == "numpy.linalg") r_.modules["numpy"] = "numpy";
        else r_.modules[s->alias] = s->name;
      }
      collect_imports(s->body);
      collect_imports(s->orelse);
    }
  }

  void targets_of(const Expr& t, std::set<std::string>* out) {
    if (t.kind == ExprKind::kName) out->insert(t.text);
    if (t.kind == ExprKind::kTuple || t.kind == ExprKind::kList)
      for (const auto& x : t.items) targets_of(*x, out);
  }

  void count_top_level(const Stmt& s) {
    std::set<std::string> names;
    if (s.kind == StmtKind::kAssign)
      for (const auto& t : s.targets) targets_of(*t, &names);
    if (s.kind == StmtKind::kAugAssign) targets_of(*s.targets[0], &names);
    if (s.kind == StmtKind::kAssign || s.kind == StmtKind::kAugAssign)
      for (const auto& t : s.targets)
        if (t->kind == ExprKind::kSubscript) {
          const Expr* root = t.get();
          while (root->kind == ExprKind::kSubscript) root = root->items[0].get();
          if (root->kind == ExprKind::kName) names.insert(root->text);
        }
    if (s.kind == StmtKind::kDef || s.kind == StmtKind::kFor) names.insert(s.name);
    for (const auto& n : names) {
      ++assign_count_[n];
      top_all_.insert(n);
    }
    if (s.kind == StmtKind::kDef) {
      if (!first_line_.count(s.name)) first_line_[s.name] = s.line;
      def_of_[s.name] = &s;
    }
    for (const auto& n : names)
      if (!first_line_.count(n)) first_line_[n] = s.line;
    if (s.kind == StmtKind::kFor) assign_count_[s.name] += 1;  // a loop variable changes
    if (s.kind == StmtKind::kDef) return;                     // names inside a def are its locals
    for (const auto& c : s.body) count_top_level(*c);
    for (const auto& c : s.orelse) count_top_level(*c);
  }

  void locals_of(const std::vector<StmtPtr>& body, std::set<std::string>* out) {
    for (const auto& s : body) {
      if (s->kind == StmtKind::kAssign)
        for (const auto& t : s->targets) targets_of(*t, out);
      if (s->kind == StmtKind::kAugAssign) targets_of(*s->targets[0], out);
      if (s->kind == StmtKind::kFor) out->insert(s->name);
      locals_of(s->body, out);
      locals_of(s->orelse, out);
    }
  }

  // ---- statements ----
  void block(const std::vector<StmtPtr>& body, Scope& s) {
    for (const auto& st : body) {
      if (s.terminated) return;  // unreachable code after return is not checked
      stmt(*st, s);
    }
  }

  void stmt(const Stmt& st, Scope& s) {
    switch (st.kind) {
      case StmtKind::kAssign: {
        const MaybeAbs v = expr(*st.value, s);
        for (const auto& t : st.targets) assign(*t, v, s);
        return;
      }
      case StmtKind::kAugAssign: {
        const Expr& t = *st.targets[0];
        const MaybeAbs cur = expr(t, s);
        const MaybeAbs rhs = expr(*st.value, s);
        MaybeAbs r;
        if (cur && rhs) {
          try {
            r = known(arithmetic(static_cast<int>(st.binop), cur->v, rhs->v), cur->exact && rhs->exact);
          } catch (const ArgumentError& a) {
            fail(st.line, st.column, a.expected, a.found, a.hint);
          }
        }
        assign(t, r, s);
        return;
      }
      case StmtKind::kIf: {
        expr(*st.value, s);
        Scope a = s, b = s;
        block(st.body, a);
        block(st.orelse, b);
        join(s, a, b);
        return;
      }
      case StmtKind::kFor: {
        Scope inner = s;
        inner.assigned.insert(st.name);
        inner.values[st.name] = Abs{Value::number(std::numeric_limits<double>::quiet_NaN()), false};
        block(st.body, inner);  // the first iteration; values merged below cover the later ones
        const bool runs = st.range_step > 0 ? st.range_start < st.range_stop : st.range_start > st.range_stop;
        const Scope before = s;
        join(s, before, inner);
        if (runs) {  // the body runs at least once: what it assigns is assigned after the loop
          s.assigned = inner.assigned;
          s.terminated = inner.terminated;
        } else {
          s.assigned = before.assigned;
          s.terminated = false;
        }
        return;
      }
      case StmtKind::kDef: {
        if (s.def)
          fail(st.line, st.column, "a def at top level", "a def inside \"" + s.def->name + "\"",
               "define helper functions at top level");
        for (const auto& d : st.defaults) expr(*d, s);
        std::set<std::string> locals(st.params.begin(), st.params.end());
        locals_of(st.body, &locals);
        r_.locals[&st] = std::move(locals);
        defs_.push_back(&st);
        s.assigned.insert(st.name);
        s.values.erase(st.name);
        return;
      }
      case StmtKind::kReturn:
        if (!s.def) fail(st.line, st.column, "return inside a def", "return at top level");
        if (st.value) expr(*st.value, s);
        s.terminated = true;
        return;
      case StmtKind::kImport: case StmtKind::kPass: return;
    }
  }

  void join(Scope& out, const Scope& a, const Scope& b) {
    if (a.terminated && !b.terminated) {
      out.assigned = b.assigned;
      out.values = b.values;
      out.terminated = false;
      return;
    }
    if (b.terminated && !a.terminated) {
      out.assigned = a.assigned;
      out.values = a.values;
      out.terminated = false;
      return;
    }
    std::set<std::string> both;
    for (const auto& n : a.assigned)
      if (b.assigned.count(n)) both.insert(n);
    std::map<std::string, Abs> vals;
    for (const auto& [n, x] : a.values) {
      auto it = b.values.find(n);
      if (it == b.values.end()) continue;
      if (MaybeAbs m = merge(x, it->second)) vals[n] = *m;
    }
    out.assigned = std::move(both);
    out.values = std::move(vals);
    out.terminated = a.terminated && b.terminated;
  }

  void set_value(Scope& s, const std::string& n, const MaybeAbs& v) {
    if (v) s.values[n] = *v;
    else s.values.erase(n);
  }

  void assign(const Expr& t, const MaybeAbs& v, Scope& s) {
    switch (t.kind) {
      case ExprKind::kName:
        s.assigned.insert(t.text);
        set_value(s, t.text, v);
        return;
      case ExprKind::kTuple: case ExprKind::kList:
        for (std::size_t k = 0; k < t.items.size(); ++k) {
          MaybeAbs part;
          if (v && v->v.is_list() && v->v.as_list().size() == t.items.size())
            part = known(v->v.as_list()[k], v->exact);
          else if (v && !(v->v.is_list() || (v->v.is_array() && v->v.ndim() == 1)))
            fail(t, std::to_string(t.items.size()) + " values to unpack", v->v.describe());
          else if (v && v->v.is_list())
            fail(t, std::to_string(t.items.size()) + " values to unpack",
                 std::to_string(v->v.as_list().size()) + " values");
          assign(*t.items[k], part, s);
        }
        return;
      case ExprKind::kSubscript: {
        const Expr* root = &t;
        while (root->kind == ExprKind::kSubscript) root = root->items[0].get();
        if (root->kind != ExprKind::kName) fail(t, "a name or element to assign to", "an expression");
        const std::string& n = root->text;
        if (s.def && !s.locals->count(n))
          fail(*root, "a local variable to modify", "the global \"" + n + "\"",
               "functions cannot modify globals; copy it first: " + n + "_local = " + n + ".copy()");
        read_name(*root, s);
        // Element assignment: check it on what is known about the container.
        const Expr& container = *t.items[0];
        std::vector<MaybeAbs> idx;
        for (std::size_t k = 1; k < t.items.size(); ++k) idx.push_back(index_abs(*t.items[k], s));
        if (container.kind != ExprKind::kName) {
          s.values.erase(n);
          return;
        }
        auto it = s.values.find(n);
        if (it == s.values.end()) return;
        Abs target = it->second;
        bool exact_idx = true;
        std::vector<IndexItem> items;
        const Value* key = nullptr;
        Value key_value;
        if (!index_items(t, idx, target.v, &items, &key_value, &key, &exact_idx)) {
          if (target.v.is_array()) it->second = Abs{blur(target.v), false};
          else s.values.erase(it);
          return;
        }
        if (!v) {
          if (target.v.is_array()) it->second = Abs{blur(target.v), false};
          else s.values.erase(it);
          return;
        }
        try {
          Value copy = target.v;
          index_write(copy, items, key, v->v);
          if (MaybeAbs r = known(copy, target.exact && v->exact && exact_idx)) it->second = *r;
          else s.values.erase(it);
        } catch (const ArgumentError& a) {
          if (exact_idx || target.v.is_array()) fail(t, a.expected, a.found, a.hint);
          s.values.erase(it);
        }
        return;
      }
      default: fail(t, "a name or element to assign to", "an expression");
    }
  }

  // ---- names ----
  bool is_variable(const std::string& n, const Scope& s) const {
    if (s.def) return s.locals->count(n) || top_all_.count(n) || globals_.count(n);
    return s.assigned.count(n) || globals_.count(n) || top_all_.count(n);
  }

  bool is_builtin_name(const std::string& n) const {
    if (b_.constants.count(n) || b_.functions.count(n)) return true;
    if (n.find('.') == std::string::npos && library_functions().count(n)) return true;
    return false;
  }

  std::vector<std::string> visible(const Scope& s) const {
    std::vector<std::string> v;
    if (s.def)
      for (const auto& n : *s.locals) v.push_back(n);
    for (const auto& n : s.def ? top_all_ : s.assigned) v.push_back(n);
    for (const auto& n : globals_) v.push_back(n);
    for (const auto& [n, unused] : b_.constants) v.push_back(n);
    for (const auto& [n, unused] : b_.functions) v.push_back(n);
    for (const auto& [n, unused] : library_functions())
      if (n.find('.') == std::string::npos) v.push_back(n);
    return v;
  }

  // Checks that reading `e` (a name) is valid here; returns what is known about it.
  MaybeAbs read_name(const Expr& e, const Scope& s) {
    const std::string& n = e.text;
    if (s.def && s.locals->count(n)) {
      if (!s.assigned.count(n)) {
        const bool global = top_all_.count(n) || globals_.count(n) || is_builtin_name(n);
        fail(e, "\"" + n + "\" to be assigned on every path before it is read", "a path where it is not assigned",
             global ? "assigning \"" + n + "\" anywhere in \"" + s.def->name +
                          "\" makes it local there; use another name for the local value"
                    : "");
      }
      auto it = s.values.find(n);
      return it == s.values.end() ? MaybeAbs() : MaybeAbs(it->second);
    }
    if (!s.def) {
      if (s.assigned.count(n) || globals_.count(n)) {
        auto it = s.values.find(n);
        return it == s.values.end() ? MaybeAbs() : MaybeAbs(it->second);
      }
    } else if (top_all_.count(n) || globals_.count(n)) {
      auto it = top_values_.find(n);
      return it == top_values_.end() ? MaybeAbs() : MaybeAbs(it->second);
    }
    if (auto it = b_.constants.find(n); it != b_.constants.end()) return known(it->second, true);
    if (is_builtin_name(n)) return std::nullopt;
    if (r_.modules.count(n))
      fail(e, "a value", "the module \"" + n + "\"", "use its functions, e.g. " + n + ".zeros(3)");
    if (!s.def && top_all_.count(n))
      fail(e, "a defined name", "\"" + n + "\" before its assignment",
           "\"" + n + "\" is first assigned at line " + std::to_string(first_line_[n]) + "; move that line up");
    fail(e, "a defined name", "\"" + n + "\"", did_you_mean(n, visible(s)));
  }

  // Resolves a dotted name rooted at a non-variable: returns true and sets *key when it names a library or
  // Builtins entry; reports unknown module members and attributes of undefined objects.
  bool qualified(const Expr& e, const Scope& s, std::string* key) {
    std::vector<std::string> parts;
    const Expr* cur = &e;
    while (cur->kind == ExprKind::kAttribute) {
      parts.push_back(cur->text);
      cur = cur->items[0].get();
    }
    if (cur->kind != ExprKind::kName || is_variable(cur->text, s)) return false;
    const std::string& root = cur->text;
    auto m = r_.modules.find(root);
    std::string q = m != r_.modules.end() ? m->second : root;
    std::string shown = root;
    for (auto it = parts.rbegin(); it != parts.rend(); ++it) {
      q += "." + *it;
      shown += "." + *it;
    }
    if (library_constants().count(q) || library_functions().count(q) || b_.constants.count(q) ||
        b_.functions.count(q)) {
      *key = q;
      return true;
    }
    // A prefix naming a Builtins constant (an object): the rest are attributes of that value.
    for (std::string prefix = q; prefix.rfind('.') != std::string::npos;) {
      prefix = prefix.substr(0, prefix.rfind('.'));
      if (b_.constants.count(prefix) || library_constants().count(prefix)) return false;
    }
    if (m != r_.modules.end()) {
      std::vector<std::string> names;
      const std::string& module = m->second;
      for (const auto& [k, unused] : library_functions())
        if (k.compare(0, module.size() + 1, module + ".") == 0) names.push_back(root + k.substr(module.size()));
      for (const auto& [k, unused] : library_constants())
        if (k.compare(0, module.size() + 1, module + ".") == 0) names.push_back(root + k.substr(module.size()));
      fail(e, "a function or constant of " + module + " that the language provides", "\"" + shown + "\"",
           did_you_mean(shown, names));
    }
    if (!is_builtin_name(root))
      fail(*cur, "a defined name", "\"" + root + "\" (in \"" + shown + "\")", did_you_mean(root, visible(s)));
    return false;
  }

  // ---- expressions ----
  MaybeAbs index_abs(const Expr& it, Scope& s) {
    if (it.kind == ExprKind::kSlice) {
      Value::List parts;
      bool exact = true;
      for (const auto& p : it.items) {
        if (!p) {
          parts.push_back(Value::none());
          continue;
        }
        MaybeAbs a = expr(*p, s);
        if (!a || !a->exact) exact = false;
        parts.push_back(a ? a->v : Value::none());
      }
      if (!exact) return std::nullopt;
      return Abs{Value::list(std::move(parts)), true};
    }
    return expr(it, s);
  }

  // Builds index items for the library from what is known; false when the selection's shape is not known.
  bool index_items(const Expr& sub, const std::vector<MaybeAbs>& idx, const Value& obj, std::vector<IndexItem>* items,
                   Value* key_value, const Value** key, bool* exact) {
    for (std::size_t k = 0; k < idx.size(); ++k) {
      const Expr& it = *sub.items[k + 1];
      IndexItem item;
      if (it.kind == ExprKind::kSlice) {
        if (!idx[k]) return false;
        item.is_slice = true;
        const Value::List& p = idx[k]->v.as_list();
        std::optional<double>* parts[3] = {&item.lo, &item.hi, &item.step};
        for (int j = 0; j < 3; ++j) {
          if (p[j].is_none()) continue;
          if (!p[j].is_scalar()) fail(*it.items[j], "an integer slice bound", p[j].describe());
          *parts[j] = p[j].as_number();
        }
      } else {
        if (obj.is_dict() && idx.size() == 1) {
          if (!idx[k] || !idx[k]->exact) return false;
          *key_value = idx[k]->v;
          *key = key_value;
          return true;
        }
        if (!idx[k]) return false;
        const Value& v = idx[k]->v;
        if (v.is_list() || v.is_array())
          fail(it, "an integer index or a slice", v.describe(),
               "index lists are not supported; build the vector with np.array([v[i], v[j]])");
        if (!v.is_scalar()) fail(it, "an integer index or a slice", v.describe());
        if (!idx[k]->exact) {
          *exact = false;
          item.index = 0;  // any position: only the shape of the result is tracked
          if (!obj.is_array()) return false;
          const Eigen::Index n = k == 0 ? obj.array().rows() : obj.array().cols();
          if (n == 0) return false;
        } else {
          item.index = v.as_number();
        }
      }
      items->push_back(item);
    }
    return true;
  }

  void check_call_args(const NativeFunction& f, std::size_t npos, const std::vector<std::string>& kws,
                       const Expr& at) {
    std::size_t filled = npos;
    std::vector<std::string> rest;
    for (const auto& k : kws) {
      auto it = std::find(f.params.begin(), f.params.end(), k);
      if (it != f.params.end() && static_cast<std::size_t>(it - f.params.begin()) < npos)
        fail(at, f.name + " with one value per argument", "argument \"" + k + "\" given twice");
    }
    bool moved = true;
    std::vector<std::string> left = kws;
    while (moved && filled < f.params.size()) {
      moved = false;
      auto it = std::find(left.begin(), left.end(), f.params[filled]);
      if (it != left.end()) {
        left.erase(it);
        ++filled;
        moved = true;
      }
    }
    for (const auto& k : left) {
      const bool ok = std::find(f.params.begin(), f.params.end(), k) != f.params.end() ||
                      std::find(f.keywords.begin(), f.keywords.end(), k) != f.keywords.end();
      if (!ok) {
        std::vector<std::string> names = f.params;
        names.insert(names.end(), f.keywords.begin(), f.keywords.end());
        fail(at, names.empty() ? f.name + " without keyword arguments"
                               : "a keyword argument of " + f.name + " (" + join_names(names) + ")",
             "\"" + k + "=\"", did_you_mean(k, names));
      }
    }
    const int n = static_cast<int>(filled);
    if (n < f.min_args) {
      const std::string missing = filled < f.params.size() ? " \"" + f.params[filled] + "\"" : "";
      fail(at, f.name + " with at least " + std::to_string(f.min_args) + " argument" + (f.min_args == 1 ? "" : "s"),
           std::to_string(n) + " (missing" + missing + ")");
    }
    if (f.max_args >= 0 && n > f.max_args)
      fail(at, f.name + " with at most " + std::to_string(f.max_args) + " argument" + (f.max_args == 1 ? "" : "s"),
           std::to_string(n));
  }

  void check_def_call(const Stmt& def, std::size_t npos, const std::vector<std::string>& kws, const Expr& at) {
    const std::string fname = def.name + "(" + join_names(def.params) + ")";
    const std::size_t np = def.params.size(), nd = def.defaults.size();
    if (npos > np)
      fail(at, fname + " with at most " + std::to_string(np) + " arguments", std::to_string(npos) + " arguments");
    std::vector<bool> filled(np, false);
    for (std::size_t i = 0; i < npos; ++i) filled[i] = true;
    for (const auto& k : kws) {
      auto it = std::find(def.params.begin(), def.params.end(), k);
      if (it == def.params.end()) fail(at, "a parameter of " + fname, "keyword \"" + k + "=\"", did_you_mean(k, def.params));
      const std::size_t i = static_cast<std::size_t>(it - def.params.begin());
      if (filled[i]) fail(at, fname + " with one value per argument", "argument \"" + k + "\" given twice");
      filled[i] = true;
    }
    for (std::size_t i = 0; i + nd < np; ++i)
      if (!filled[i])
        fail(at, "a value for parameter \"" + def.params[i] + "\" of " + fname, std::to_string(npos) + " arguments");
  }

  MaybeAbs call(const Expr& e, Scope& s) {
    const Expr& callee = *e.items[0];
    std::vector<MaybeAbs> args;
    for (std::size_t k = 1; k < e.items.size(); ++k) args.push_back(expr(*e.items[k], s));
    std::vector<MaybeAbs> kwargs;
    for (const auto& kv : e.kwargs) kwargs.push_back(expr(*kv, s));
    const std::size_t npos = args.size();
    std::string key;
    if (callee.kind == ExprKind::kAttribute) {
      if (!qualified(callee, s, &key)) {
        expr(*callee.items[0], s);  // a method of a value: checked at run time
        return std::nullopt;
      }
    } else if (callee.kind == ExprKind::kName) {
      const std::string& n = callee.text;
      if (is_variable(n, s)) {
        read_name(callee, s);
        auto d = def_of_.find(n);
        if (d != def_of_.end() && assign_count_[n] == 1 && !(s.def && s.locals->count(n)))
          check_def_call(*d->second, npos, e.keywords, e);
        return std::nullopt;
      }
      if (b_.constants.count(n)) return std::nullopt;  // e.g. a callable object: checked at run time
      if (!b_.functions.count(n) && !library_functions().count(n)) {
        read_name(callee, s);  // reports the unknown name
        return std::nullopt;
      }
      key = n;
    } else {
      expr(callee, s);
      return std::nullopt;
    }
    if (auto it = b_.functions.find(key); it != b_.functions.end()) {
      NativeFunction f = it->second;
      if (f.name.empty()) f.name = key;
      check_call_args(f, npos, e.keywords, e);
      return std::nullopt;  // caller's functions (template constructors) run only at run time
    }
    auto lf = library_functions().find(key);
    if (lf == library_functions().end()) return std::nullopt;  // a constant being called: run time reports it
    check_call_args(lf->second, npos, e.keywords, e);
    // Evaluate what follows from the known arguments.
    bool all_known = true, all_exact = true;
    for (const auto& a : args) {
      all_known = all_known && a.has_value();
      all_exact = all_exact && a && a->exact;
    }
    for (const auto& a : kwargs) {
      all_known = all_known && a.has_value();
      all_exact = all_exact && a && a->exact;
    }
    if (!all_known || (!all_exact && !data_only(key))) {
      // Some functions return a number whatever their (valid) arguments are.
      static const std::set<std::string> kScalarResult = {"float", "int", "len", "round", "numpy.linalg.norm"};
      if (kScalarResult.count(key) || key.compare(0, 5, "math.") == 0)
        return Abs{Value::number(std::numeric_limits<double>::quiet_NaN()), false};
      return std::nullopt;
    }
    CallArgs ca;
    for (const auto& a : args) ca.positional.push_back(a->v);
    for (std::size_t k = 0; k < e.keywords.size(); ++k) ca.keywords.emplace_back(e.keywords[k], kwargs[k]->v);
    // Keyword-to-slot matching as the evaluator does it.
    const NativeFunction& f = lf->second;
    bool moved = true;
    while (moved && ca.positional.size() < f.params.size()) {
      moved = false;
      for (auto it = ca.keywords.begin(); it != ca.keywords.end(); ++it)
        if (it->first == f.params[ca.positional.size()]) {
          ca.positional.push_back(it->second);
          ca.keywords.erase(it);
          moved = true;
          break;
        }
    }
    if (static_cast<int>(ca.positional.size()) < f.min_args) return std::nullopt;
    try {
      Value r = f.fn(ca);
      return known(all_exact ? r : blur(r), all_exact);
    } catch (const ArgumentError& a) {
      fail(e, a.expected, a.found, a.hint);
    }
  }

  MaybeAbs expr(const Expr& e, Scope& s) {
    try {
      return expr_inner(e, s);
    } catch (const ArgumentError& a) {
      fail(e, a.expected, a.found, a.hint);
    }
  }

  MaybeAbs expr_inner(const Expr& e, Scope& s) {
    switch (e.kind) {
      case ExprKind::kNumber: return Abs{Value::number(e.number), true};
      case ExprKind::kBool: return Abs{Value::boolean(e.flag), true};
      case ExprKind::kString: return Abs{Value::string(e.text), true};
      case ExprKind::kNone: return Abs{Value::none(), true};
      case ExprKind::kName: return read_name(e, s);
      case ExprKind::kList: case ExprKind::kTuple: {
        Value::List items;
        bool all = true, exact = true;
        for (const auto& it : e.items) {
          MaybeAbs a = expr(*it, s);
          if (!a) all = false;
          else {
            exact = exact && a->exact;
            items.push_back(a->v);
          }
        }
        if (!all) return std::nullopt;
        return known(Value::list(std::move(items)), exact);
      }
      case ExprKind::kDict: {
        Value::Dict d;
        bool all = true;
        for (std::size_t k = 0; k + 1 < e.items.size(); k += 2) {
          MaybeAbs key = expr(*e.items[k], s);
          MaybeAbs val = expr(*e.items[k + 1], s);
          if (key && key->exact && !key->v.is_string()) fail(*e.items[k], "a string as dict key", key->v.describe());
          if (!key || !key->exact || !val || !val->exact) all = false;
          else d[key->v.as_string()] = val->v;
        }
        if (!all) return std::nullopt;
        return known(Value::dict(std::move(d)), true);
      }
      case ExprKind::kNeg: case ExprKind::kPos: {
        MaybeAbs a = expr(*e.items[0], s);
        if (!a) return std::nullopt;
        if (!a->v.is_scalar() && !a->v.is_array())
          fail(e, std::string("a number or array after unary \"") + (e.kind == ExprKind::kNeg ? "-" : "+") + "\"",
               a->v.describe());
        if (e.kind == ExprKind::kPos) return Abs{a->v.is_bool() ? Value::number(a->v.as_number()) : a->v, a->exact};
        return known(arithmetic(static_cast<int>(BinOp::kMul), Value::number(-1.0), a->v), a->exact);
      }
      case ExprKind::kNot: expr(*e.items[0], s); return std::nullopt;
      case ExprKind::kBinary: {
        MaybeAbs a = expr(*e.items[0], s);
        MaybeAbs b = expr(*e.items[1], s);
        if (!a || !b) return std::nullopt;
        return known(arithmetic(static_cast<int>(e.binop), a->v, b->v), a->exact && b->exact);
      }
      case ExprKind::kCompare: case ExprKind::kAnd: case ExprKind::kOr:
        for (const auto& it : e.items) expr(*it, s);
        return std::nullopt;
      case ExprKind::kIfElse: {
        expr(*e.items[1], s);
        MaybeAbs a = expr(*e.items[0], s);
        MaybeAbs b = expr(*e.items[2], s);
        return merge(a, b);
      }
      case ExprKind::kCall: return call(e, s);
      case ExprKind::kAttribute: {
        std::string key;
        if (qualified(e, s, &key)) {
          if (auto it = library_constants().find(key); it != library_constants().end()) return Abs{it->second, true};
          if (auto it = b_.constants.find(key); it != b_.constants.end()) return known(it->second, true);
          return std::nullopt;
        }
        MaybeAbs obj = expr(*e.items[0], s);
        if (!obj || !obj->v.is_array()) return std::nullopt;
        const Value& v = obj->v;
        if (e.text == "T") return Abs{v.ndim() == 2 ? Value::matrix(v.array().transpose()) : v, obj->exact};
        if (e.text == "shape") {
          Value::List dims = {Value::number(static_cast<double>(v.array().rows()))};
          if (v.ndim() == 2) dims.push_back(Value::number(static_cast<double>(v.array().cols())));
          return Abs{Value::list(std::move(dims)), true};
        }
        if (e.text == "size") return Abs{Value::number(static_cast<double>(v.size())), true};
        if (e.text == "ndim") return Abs{Value::number(v.ndim()), true};
        return std::nullopt;
      }
      case ExprKind::kSubscript: {
        MaybeAbs obj = expr(*e.items[0], s);
        std::vector<MaybeAbs> idx;
        for (std::size_t k = 1; k < e.items.size(); ++k) idx.push_back(index_abs(*e.items[k], s));
        if (!obj) return std::nullopt;
        std::vector<IndexItem> items;
        Value key_value;
        const Value* key = nullptr;
        bool exact_idx = true;
        if (!index_items(e, idx, obj->v, &items, &key_value, &key, &exact_idx)) return std::nullopt;
        Value r;
        try {
          r = index_read(obj->v, items, key);
        } catch (const ArgumentError& a) {
          if (exact_idx) fail(e, a.expected, a.found, a.hint);
          return std::nullopt;
        }
        const bool exact = obj->exact && exact_idx;
        return known(exact ? r : blur(r), exact);
      }
      case ExprKind::kSlice: fail(e, "an expression", "a slice outside of [...]");
    }
    return std::nullopt;
  }

  const Module& m_;
  const Builtins& b_;
  const CompileOptions& o_;
  CheckResult r_;
  std::set<std::string> globals_;
  std::set<std::string> top_all_;
  std::map<std::string, int> assign_count_;
  std::map<std::string, int> first_line_;
  std::map<std::string, const Stmt*> def_of_;
  std::map<std::string, Abs> top_values_;
  std::vector<const Stmt*> defs_;
};

}  // namespace

CheckResult check(const Module& module, const Builtins& builtins, const CompileOptions& options) {
  return Checker(module, builtins, options).run();
}

}  // namespace mcv::lang
