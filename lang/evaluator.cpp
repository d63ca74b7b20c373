#include "lang/evaluator.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <functional>

#include "lang/builtins_numpy.h"
#include "lang/checker.h"
#include "lang/parser.h"

namespace mcv::lang {
namespace detail {

struct ProgramImpl {
  Module module;
  Builtins builtins;
  Limits limits;
  CheckResult info;
  std::map<std::string, Value> natives;  // builtins.functions as callable values
};

}  // namespace detail

namespace {

using detail::ProgramImpl;

const std::map<std::string, Value>& library_values() {
  static const std::map<std::string, Value> values = [] {
    std::map<std::string, Value> v;
    for (const auto& [key, fn] : library_functions()) v[key] = Value::native(std::make_shared<NativeFunction>(fn));
    return v;
  }();
  return values;
}

struct Budget {
  Limits limits;
  long long steps = 0;
  int depth = 0;
};

struct Frame {
  std::map<std::string, Value> vars;
  const std::set<std::string>* locals = nullptr;
  bool returned = false;
  Value result;
};

std::string join_names(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

class Interp {
 public:
  Interp(std::shared_ptr<const ProgramImpl> p, Environment* top, const Environment& globals, Budget& budget,
         Frame* frame)
      : p_(std::move(p)), top_(top), g_(globals), b_(budget), frame_(frame) {}

  void exec_block(const std::vector<StmtPtr>& body) {
    for (const auto& s : body) {
      exec(*s);
      if (frame_ && frame_->returned) return;
    }
  }

  Value eval(const Expr& e) {
    tick(e, 1);
    try {
      return eval_inner(e);
    } catch (const ArgumentError& a) {
      throw LangError(step(), e.line, e.column, a.expected, a.found, a.hint);
    }
  }

  Value call_function(const Value& fn, CallArgs args, int line, int column) {
    if (fn.as_native()) return call_native(*fn.as_native(), std::move(args), line, column);
    if (fn.as_function()) return call_def(*fn.as_function(), std::move(args), line, column);
    throw LangError(step(), line, column, "a function to call", fn.describe());
  }

 private:
  const std::string& step() const { return p_->module.step; }

  [[noreturn]] void fail(int line, int column, const std::string& expected, const std::string& found,
                         const std::string& hint = "") const {
    throw LangError(step(), line, column, expected, found, hint);
  }
  [[noreturn]] void fail(const Expr& e, const std::string& expected, const std::string& found,
                         const std::string& hint = "") const {
    fail(e.line, e.column, expected, found, hint);
  }

  void tick(const Expr& e, long long cost) { tick(e.line, e.column, cost); }
  void tick(int line, int column, long long cost) {
    b_.steps += cost;
    if (b_.steps > b_.limits.max_steps)
      fail(line, column, "an evaluation within " + std::to_string(b_.limits.max_steps) + " steps",
           "a longer computation here", "keep loop bounds and array sizes small; converters must be cheap");
  }
  // Multiply-adds of a @ b, in steps (64 per step), for operands whose shapes allow the product.
  static long long matmul_cost(const Value& a, const Value& b) {
    if (!a.is_array() || !b.is_array()) return 0;
    const double r = a.ndim() == 2 ? static_cast<double>(a.array().rows()) : 1.0;
    const double k = static_cast<double>(b.array().rows());
    const double c = b.ndim() == 2 ? static_cast<double>(b.array().cols()) : 1.0;
    return static_cast<long long>(std::min(r * k * c / 64.0, 1e15));
  }

  // Work of a native call, in steps, charged before it runs: cubic for factorizations, the product's
  // multiply-adds for dot/matmul, the argument sizes otherwise.
  static long long native_cost(const NativeFunction& f, const CallArgs& a) {
    double elements = 0;
    for (const auto& v : a.positional)
      if (v.is_array()) elements += static_cast<double>(v.size());
    if ((f.name == "np.dot" || f.name == "np.matmul") && a.positional.size() == 2)
      return matmul_cost(a.positional[0], a.positional[1]);
    if (f.name == "np.linalg.inv" || f.name == "np.linalg.solve")
      return static_cast<long long>(std::min(std::pow(elements, 1.5) / 64.0, 1e15));
    return static_cast<long long>(elements / 64.0);
  }

  void charge(const Value& v, const Expr& e) {
    if (v.is_array()) tick(e, v.size() / 64);
    else if (v.is_list()) tick(e, static_cast<long long>(v.as_list().size()) / 64);
  }

  void check_nesting(int depth, const Expr& e) const {
    if (depth > kMaxValueNesting)
      fail(e, "lists and dicts nested at most " + std::to_string(kMaxValueNesting) + " deep",
           "a nesting of " + std::to_string(depth));
  }

  // ---- names ----
  bool is_local(const std::string& n) const { return frame_ && frame_->locals->count(n); }
  const Value* variable(const std::string& n, const Expr& at) const {
    if (is_local(n)) {
      auto it = frame_->vars.find(n);
      if (it == frame_->vars.end())
        fail(at, "\"" + n + "\" to be assigned before it is read", "a read before any assignment");
      return &it->second;
    }
    return g_.find(n);
  }
  bool is_variable(const std::string& n) const { return is_local(n) || g_.find(n); }

  const Value* resolve_global_name(const std::string& n) const {
    if (auto it = p_->builtins.constants.find(n); it != p_->builtins.constants.end()) return &it->second;
    if (auto it = p_->natives.find(n); it != p_->natives.end()) return &it->second;
    const auto& lib = library_values();
    if (n.find('.') == std::string::npos)
      if (auto it = lib.find(n); it != lib.end()) return &it->second;
    return nullptr;
  }

  const Value* resolve_qualified(const std::string& q) const {
    if (auto it = library_constants().find(q); it != library_constants().end()) return &it->second;
    if (auto it = library_values().find(q); it != library_values().end()) return &it->second;
    if (auto it = p_->builtins.constants.find(q); it != p_->builtins.constants.end()) return &it->second;
    if (auto it = p_->natives.find(q); it != p_->natives.end()) return &it->second;
    return nullptr;
  }

  std::vector<std::string> visible_names() const {
    std::vector<std::string> v;
    if (frame_)
      for (const auto& n : *frame_->locals) v.push_back(n);
    for (const auto& [n, unused] : g_.globals) v.push_back(n);
    for (const auto& [n, unused] : p_->builtins.constants) v.push_back(n);
    for (const auto& [n, unused] : p_->natives) v.push_back(n);
    for (const auto& [n, unused] : library_functions())
      if (n.find('.') == std::string::npos) v.push_back(n);
    return v;
  }

  Value name(const Expr& e) const {
    if (const Value* v = variable(e.text, e)) return *v;
    if (const Value* v = resolve_global_name(e.text)) return *v;
    if (p_->info.modules.count(e.text))
      fail(e, "a value", "the module \"" + e.text + "\"", "use its functions, e.g. " + e.text + ".zeros(3)");
    fail(e, "a defined name", "\"" + e.text + "\"", did_you_mean(e.text, visible_names()));
  }

  // Dotted name of an attribute chain rooted at a name that is not a variable, modules resolved.
  bool qualified(const Expr& e, std::string* q, std::string* root) const {
    std::vector<const std::string*> parts;
    const Expr* cur = &e;
    while (cur->kind == ExprKind::kAttribute) {
      parts.push_back(&cur->text);
      cur = cur->items[0].get();
    }
    if (cur->kind != ExprKind::kName || is_variable(cur->text)) return false;
    *root = cur->text;
    auto m = p_->info.modules.find(cur->text);
    *q = m != p_->info.modules.end() ? m->second : cur->text;
    for (auto it = parts.rbegin(); it != parts.rend(); ++it) *q += "." + **it;
    return true;
  }

  [[noreturn]] void unknown_qualified(const Expr& e, const std::string& q, const std::string& root) const {
    const bool is_module = p_->info.modules.count(root) > 0;
    std::string shown = q;
    if (is_module) shown = root + q.substr(q.find('.'));
    if (is_module) {
      const std::string module = p_->info.modules.at(root);
      std::vector<std::string> names;
      for (const auto& [k, unused] : library_functions())
        if (k.compare(0, module.size() + 1, module + ".") == 0) names.push_back(root + k.substr(module.size()));
      for (const auto& [k, unused] : library_constants())
        if (k.compare(0, module.size() + 1, module + ".") == 0) names.push_back(root + k.substr(module.size()));
      fail(e, "a function or constant of " + module + " that the language provides", "\"" + shown + "\"",
           did_you_mean(shown, names));
    }
    fail(e, "a defined name", "\"" + root + "\" (in \"" + shown + "\")", did_you_mean(root, visible_names()));
  }

  // ---- expressions ----
  Value eval_inner(const Expr& e) {
    switch (e.kind) {
      case ExprKind::kNumber: return Value::number(e.number);
      case ExprKind::kBool: return Value::boolean(e.flag);
      case ExprKind::kString: return Value::string(e.text);
      case ExprKind::kNone: return Value::none();
      case ExprKind::kName: return name(e);
      case ExprKind::kList: case ExprKind::kTuple: {
        Value::List items;
        items.reserve(e.items.size());
        for (const auto& it : e.items) items.push_back(eval(*it));
        Value v = Value::list(std::move(items));
        check_nesting(v.nesting(), e);
        return v;
      }
      case ExprKind::kDict: {
        Value::Dict d;
        for (std::size_t k = 0; k + 1 < e.items.size(); k += 2) {
          const Value key = eval(*e.items[k]);
          if (!key.is_string()) fail(*e.items[k], "a string as dict key", key.describe());
          d[key.as_string()] = eval(*e.items[k + 1]);
        }
        Value v = Value::dict(std::move(d));
        check_nesting(v.nesting(), e);
        return v;
      }
      case ExprKind::kNeg: {
        const Value v = eval(*e.items[0]);
        if (!v.is_scalar() && !v.is_array()) fail(e, "a number or array after unary \"-\"", v.describe());
        return arithmetic(static_cast<int>(BinOp::kMul), Value::number(-1.0), v);
      }
      case ExprKind::kPos: {
        const Value v = eval(*e.items[0]);
        if (!v.is_scalar() && !v.is_array()) fail(e, "a number or array after unary \"+\"", v.describe());
        return v.is_bool() ? Value::number(v.as_number()) : v;
      }
      case ExprKind::kNot: return Value::boolean(!truthy(eval(*e.items[0])));
      case ExprKind::kBinary: {
        const Value a = eval(*e.items[0]);
        const Value b = eval(*e.items[1]);
        if (e.binop == BinOp::kMatMul) tick(e, matmul_cost(a, b));  // charged before the work is done
        Value r = arithmetic(static_cast<int>(e.binop), a, b);
        charge(r, e);
        return r;
      }
      case ExprKind::kCompare: {
        Value left = eval(*e.items[0]);
        Value result;
        for (std::size_t k = 0; k < e.cmp.size(); ++k) {
          Value right = eval(*e.items[k + 1]);
          result = compare(static_cast<int>(e.cmp[k]), left, right);
          if (k + 1 < e.cmp.size() && !truthy(result)) return result;
          left = std::move(right);
        }
        return result;
      }
      case ExprKind::kAnd: case ExprKind::kOr: {
        Value v = eval(*e.items[0]);
        for (std::size_t k = 1; k < e.items.size(); ++k) {
          const bool t = truthy(v);
          if (e.kind == ExprKind::kAnd ? !t : t) return v;
          v = eval(*e.items[k]);
        }
        return v;
      }
      case ExprKind::kIfElse: return truthy(eval(*e.items[1])) ? eval(*e.items[0]) : eval(*e.items[2]);
      case ExprKind::kCall: return call(e);
      case ExprKind::kAttribute: return attribute(e);
      case ExprKind::kSubscript: {
        const Value obj = eval(*e.items[0]);
        Value key;
        bool has_key = false;
        const std::vector<IndexItem> items = index_items(e, obj, &key, &has_key);
        return index_read(obj, items, has_key ? &key : nullptr);
      }
      case ExprKind::kSlice: fail(e, "an expression", "a slice outside of [...]");
    }
    fail(e, "an expression", "an unknown construct");
  }

  std::vector<IndexItem> index_items(const Expr& sub, const Value& obj, Value* key, bool* has_key) {
    std::vector<IndexItem> items;
    for (std::size_t k = 1; k < sub.items.size(); ++k) {
      const Expr& it = *sub.items[k];
      IndexItem item;
      if (it.kind == ExprKind::kSlice) {
        item.is_slice = true;
        std::optional<double>* parts[3] = {&item.lo, &item.hi, &item.step};
        for (int j = 0; j < 3; ++j) {
          if (!it.items[j]) continue;
          const Value v = eval(*it.items[j]);
          if (v.is_none()) continue;
          if (!v.is_scalar()) fail(*it.items[j], "an integer slice bound", v.describe());
          *parts[j] = v.as_number();
        }
      } else {
        const Value v = eval(it);
        if (obj.is_dict() && sub.items.size() == 2) {
          *key = v;
          *has_key = true;
          return {};
        }
        if (v.is_list() || v.is_array())
          fail(it, "an integer index or a slice", v.describe(),
               "index lists are not supported; build the vector with np.array([v[i], v[j]])");
        if (!v.is_scalar()) fail(it, "an integer index or a slice", v.describe());
        item.index = v.as_number();
      }
      items.push_back(item);
    }
    return items;
  }

  // True when a proper prefix of the dotted name `q` names a value (its attributes are then read from it).
  bool prefix_resolves(const std::string& q) const {
    for (std::string prefix = q; prefix.rfind('.') != std::string::npos;) {
      prefix = prefix.substr(0, prefix.rfind('.'));
      if (resolve_qualified(prefix)) return true;
    }
    return false;
  }

  Value attribute(const Expr& e) {
    std::string q, root;
    if (qualified(e, &q, &root)) {
      if (const Value* v = resolve_qualified(q)) return *v;
      if (!prefix_resolves(q) && (p_->info.modules.count(root) || !resolve_global_name(root)))
        unknown_qualified(e, q, root);
    }
    const Value obj = eval(*e.items[0]);
    return value_attribute(obj, e.text, e);
  }

  Value value_attribute(const Value& obj, const std::string& attr, const Expr& e) {
    if (obj.is_array()) {
      if (attr == "T") return obj.ndim() == 2 ? Value::matrix(obj.array().transpose()) : obj;
      if (attr == "shape") {
        Value::List dims = {Value::number(static_cast<double>(obj.array().rows()))};
        if (obj.ndim() == 2) dims.push_back(Value::number(static_cast<double>(obj.array().cols())));
        return Value::list(std::move(dims));
      }
      if (attr == "size") return Value::number(static_cast<double>(obj.size()));
      if (attr == "ndim") return Value::number(obj.ndim());
      fail(e, "an array attribute (T, shape, size, ndim) or method", "\"" + attr + "\"",
           did_you_mean(attr, {"T", "shape", "size", "ndim", "copy", "flatten", "reshape", "dot", "item", "sum"}));
    }
    if (obj.is_object()) {
      if (std::optional<Value> v = obj.as_object()->attribute(attr)) return *v;
      const std::vector<std::string> names = obj.as_object()->attribute_names();
      fail(e, "an attribute of " + obj.as_object()->type_name() + (names.empty() ? "" : " (" + join_names(names) + ")"),
           "\"" + attr + "\"", did_you_mean(attr, names));
    }
    if (obj.is_dict())
      fail(e, "an attribute of a dict", "\"." + attr + "\"", "read dict entries with d[\"" + attr + "\"]");
    fail(e, "a value with attributes (array or object)", obj.describe() + " with \"." + attr + "\"");
  }

  CallArgs arguments(const Expr& e) {
    CallArgs a;
    for (std::size_t k = 1; k < e.items.size(); ++k) a.positional.push_back(eval(*e.items[k]));
    for (std::size_t k = 0; k < e.keywords.size(); ++k) a.keywords.emplace_back(e.keywords[k], eval(*e.kwargs[k]));
    return a;
  }

  Value call(const Expr& e) {
    const Expr& callee = *e.items[0];
    if (callee.kind == ExprKind::kAttribute) {
      std::string q, root;
      if (qualified(callee, &q, &root)) {
        if (const Value* fn = resolve_qualified(q)) {
          const Value f = *fn;
          return finish_call(f, arguments(e), e);
        }
        if (!prefix_resolves(q) && (p_->info.modules.count(root) || !resolve_global_name(root)))
          unknown_qualified(callee, q, root);
      }
      const Value obj = eval(*callee.items[0]);
      return method(obj, callee.text, arguments(e), e);
    }
    const Value fn = eval(callee);
    if (!fn.is_callable()) fail(callee, "a function to call", fn.describe());
    return finish_call(fn, arguments(e), e);
  }

  Value finish_call(const Value& fn, CallArgs args, const Expr& e) {
    Value r = call_function(fn, std::move(args), e.line, e.column);
    charge(r, e);
    return r;
  }

  Value method(const Value& obj, const std::string& m, CallArgs a, const Expr& e) {
    auto arity = [&](std::size_t lo, std::size_t hi) {
      if (a.positional.size() < lo || a.positional.size() > hi || !a.keywords.empty())
        fail(e, "." + m + "() with " + (lo == hi ? std::to_string(lo) : std::to_string(lo) + " to " + std::to_string(hi)) +
                    " positional arguments",
             std::to_string(a.positional.size()) + " arguments" + (a.keywords.empty() ? "" : " and keywords"));
    };
    auto lib = [&](const std::string& key, std::vector<Value> args) {
      CallArgs c;
      c.positional = std::move(args);
      return call_function(library_values().at(key), std::move(c), e.line, e.column);
    };
    if (obj.is_array()) {
      if (m == "copy") return arity(0, 0), obj;
      if (m == "flatten" || m == "ravel") {
        arity(0, 0);
        return lib("numpy.reshape", {obj, Value::number(-1)});
      }
      if (m == "reshape") {
        if (a.positional.size() == 1) return lib("numpy.reshape", {obj, a.positional[0]});
        arity(2, 2);
        return lib("numpy.reshape", {obj, Value::list(a.positional)});
      }
      if (m == "dot") return arity(1, 1), lib("numpy.dot", {obj, a.positional[0]});
      if (m == "transpose") return arity(0, 0), lib("numpy.transpose", {obj});
      if (m == "sum") return arity(0, 1), lib("numpy.sum", a.positional.empty() ? std::vector<Value>{obj}
                                                                                 : std::vector<Value>{obj, a.positional[0]});
      if (m == "mean") return arity(0, 0), lib("numpy.mean", {obj});
      if (m == "max") return arity(0, 0), lib("numpy.max", {obj});
      if (m == "min") return arity(0, 0), lib("numpy.min", {obj});
      if (m == "item") {
        arity(0, 0);
        if (obj.size() != 1) fail(e, "an array with one element for .item()", obj.describe());
        return Value::number(obj.array()(0, 0));
      }
      if (m == "tolist") {
        arity(0, 0);
        Value::List out;
        const Eigen::MatrixXd& x = obj.array();
        for (Eigen::Index r = 0; r < x.rows(); ++r) {
          if (obj.ndim() == 1) {
            out.push_back(Value::number(x(r, 0)));
          } else {
            Value::List row;
            for (Eigen::Index c = 0; c < x.cols(); ++c) row.push_back(Value::number(x(r, c)));
            out.push_back(Value::list(std::move(row)));
          }
        }
        return Value::list(std::move(out));
      }
      value_attribute(obj, m, e);  // reports the unknown attribute
    }
    if (obj.is_dict()) {
      if (m == "get") {
        arity(1, 2);
        if (!a.positional[0].is_string()) fail(e, "a string key for .get()", a.positional[0].describe());
        auto it = obj.as_dict().find(a.positional[0].as_string());
        if (it != obj.as_dict().end()) return it->second;
        return a.positional.size() > 1 ? a.positional[1] : Value::none();
      }
      if (m == "keys" || m == "values" || m == "items") {
        arity(0, 0);
        Value::List out;
        for (const auto& [k, v] : obj.as_dict()) {
          if (m == "keys") out.push_back(Value::string(k));
          else if (m == "values") out.push_back(v);
          else out.push_back(Value::list({Value::string(k), v}));
        }
        return Value::list(std::move(out));
      }
      if (m == "copy") return arity(0, 0), Value::dict(obj.as_dict());
      fail(e, "a dict method (get, keys, values, items, copy)", "\"." + m + "()\"", did_you_mean(m, {"get", "keys", "values", "items", "copy"}));
    }
    if (obj.is_list() && m == "copy") return arity(0, 0), obj;
    if (obj.is_object()) {
      const Value attr = value_attribute(obj, m, e);
      if (!attr.is_callable()) fail(e, "a method to call", "attribute \"" + m + "\" that is " + attr.describe());
      return call_function(attr, std::move(a), e.line, e.column);
    }
    fail(e, "a value with methods (array, dict or object)", obj.describe() + " with \"." + m + "()\"");
  }

  // Python-style matching of keywords to positional slots.
  void match_keywords(CallArgs& a, const std::vector<std::string>& params, const std::string& fname, int line,
                      int column) const {
    for (const auto& [k, v] : a.keywords) {
      auto it = std::find(params.begin(), params.end(), k);
      if (it != params.end() && static_cast<std::size_t>(it - params.begin()) < a.positional.size())
        fail(line, column, fname + " with one value per argument", "argument \"" + k + "\" given twice");
    }
    bool moved = true;
    while (moved) {
      moved = false;
      if (a.positional.size() >= params.size()) break;
      const std::string& next = params[a.positional.size()];
      for (auto it = a.keywords.begin(); it != a.keywords.end(); ++it) {
        if (it->first == next) {
          a.positional.push_back(std::move(it->second));
          a.keywords.erase(it);
          moved = true;
          break;
        }
      }
    }
  }

  Value call_native(const NativeFunction& f, CallArgs a, int line, int column) {
    match_keywords(a, f.params, f.name, line, column);
    for (const auto& [k, unused] : a.keywords) {
      const bool ok = std::find(f.params.begin(), f.params.end(), k) != f.params.end() ||
                      std::find(f.keywords.begin(), f.keywords.end(), k) != f.keywords.end();
      if (!ok) {
        std::vector<std::string> names = f.params;
        names.insert(names.end(), f.keywords.begin(), f.keywords.end());
        fail(line, column, names.empty() ? f.name + " without keyword arguments"
                                         : "a keyword argument of " + f.name + " (" + join_names(names) + ")",
             "\"" + k + "=\"", did_you_mean(k, names));
      }
    }
    const int n = static_cast<int>(a.positional.size());
    if (n < f.min_args) {
      const std::string missing = static_cast<std::size_t>(n) < f.params.size() ? " \"" + f.params[n] + "\"" : "";
      fail(line, column, f.name + " with at least " + std::to_string(f.min_args) + " argument" + (f.min_args == 1 ? "" : "s"),
           std::to_string(n) + " (missing" + missing + ")");
    }
    if (f.max_args >= 0 && n > f.max_args)
      fail(line, column, f.name + " with at most " + std::to_string(f.max_args) + " argument" + (f.max_args == 1 ? "" : "s"),
           std::to_string(n));
    tick(line, column, native_cost(f, a));
    try {
      return f.fn(a);
    } catch (const ArgumentError& err) {
      throw LangError(step(), line, column, err.expected, err.found, err.hint);
    } catch (const LangError&) {
      throw;
    } catch (const InputError& err) {
      throw LangError(step(), line, column, "arguments accepted by " + f.name, err.what());
    } catch (const std::exception& err) {
      throw LangError(step(), line, column, "a successful call of " + f.name, err.what());
    }
  }

  Value call_def(const FunctionDef& f, CallArgs a, int line, int column) {
    const Stmt& def = *f.def;
    const std::string fname = def.name + "(" + join_names(def.params) + ")";
    const std::size_t np = def.params.size(), nd = f.defaults.size();
    if (a.positional.size() > np)
      fail(line, column, fname + " with at most " + std::to_string(np) + " arguments",
           std::to_string(a.positional.size()) + " arguments");
    // Python binding: positional values first, keywords by name, defaults for what is left.
    std::vector<std::optional<Value>> slots(np);
    for (std::size_t i = 0; i < a.positional.size(); ++i) slots[i] = std::move(a.positional[i]);
    for (auto& [k, v] : a.keywords) {
      auto it = std::find(def.params.begin(), def.params.end(), k);
      if (it == def.params.end())
        fail(line, column, "a parameter of " + fname, "keyword \"" + k + "=\"", did_you_mean(k, def.params));
      const std::size_t i = static_cast<std::size_t>(it - def.params.begin());
      if (slots[i]) fail(line, column, fname + " with one value per argument", "argument \"" + k + "\" given twice");
      slots[i] = std::move(v);
    }
    for (std::size_t i = 0; i < np; ++i) {
      if (slots[i]) continue;
      if (i < np - nd)
        fail(line, column, "a value for parameter \"" + def.params[i] + "\" of " + fname,
             std::to_string(a.positional.size()) + " arguments");
      slots[i] = f.defaults[i - (np - nd)];
    }
    if (b_.depth >= b_.limits.max_call_depth)
      fail(line, column, "calls nested at most " + std::to_string(b_.limits.max_call_depth) + " deep",
           "a deeper chain of calls", "recursion must be bounded; write a for loop instead");
    Frame frame;
    frame.locals = &f.program->info.locals.at(&def);
    for (std::size_t i = 0; i < np; ++i) frame.vars[def.params[i]] = std::move(*slots[i]);
    ++b_.depth;
    struct DepthRestore {
      Budget& b;
      ~DepthRestore() { --b.depth; }
    } restore{b_};
    Interp inner(f.program, nullptr, g_, b_, &frame);
    inner.exec_block(def.body);
    return frame.returned ? std::move(frame.result) : Value::none();
  }

  // ---- statements ----
  void bind(const std::string& n, Value v) {
    if (frame_) frame_->vars[n] = std::move(v);
    else top_->globals[n] = std::move(v);
  }

  Value* ref(const Expr& e) {
    if (e.kind == ExprKind::kName) {
      if (frame_) {
        if (!is_local(e.text))
          fail(e, "a local variable to modify", "the global \"" + e.text + "\"",
               "functions cannot modify globals; copy it first: " + e.text + "_local = " + e.text + ".copy()");
        auto it = frame_->vars.find(e.text);
        if (it == frame_->vars.end()) fail(e, "\"" + e.text + "\" to be assigned before it is modified", "no value yet");
        return &it->second;
      }
      auto it = top_->globals.find(e.text);
      if (it == top_->globals.end()) fail(e, "a defined name", "\"" + e.text + "\"", did_you_mean(e.text, visible_names()));
      return &it->second;
    }
    if (e.kind == ExprKind::kSubscript) {
      Value* container = ref(*e.items[0]);
      Value key;
      bool has_key = false;
      const std::vector<IndexItem> items = index_items(e, *container, &key, &has_key);
      try {
        if (container->is_dict()) {
          if (!has_key) fail(e, "a string key", "an index");
          if (container->read_only()) index_write(*container, {}, &key, Value());  // reports read-only
          auto& d = container->mutable_dict();
          if (!key.is_string()) fail(e, "a string key", key.describe());
          auto it = d.find(key.as_string());
          if (it == d.end()) {
            std::vector<std::string> names;
            for (const auto& [k, unused] : d) names.push_back(k);
            fail(e, "an existing key of the dict", "\"" + key.as_string() + "\"", did_you_mean(key.as_string(), names));
          }
          return &it->second;
        }
        if (container->is_list()) {
          if (items.size() != 1 || items[0].is_slice) fail(e, "one integer index for a list element", "a slice");
          const Value elem = index_read(*container, items);  // validates the position
          (void)elem;
          double i = items[0].index;
          const double n = static_cast<double>(container->as_list().size());
          if (i < 0) i += n;
          return &container->mutable_list()[static_cast<std::size_t>(i)];
        }
      } catch (const ArgumentError& a) {
        throw LangError(step(), e.line, e.column, a.expected, a.found, a.hint);
      }
      if (container->is_array())
        fail(e, "one subscript for array elements", "a chained subscript v[i][j]", "write v[i, j] = ... instead");
      fail(e, "a dict or list element to assign into", container->describe());
    }
    fail(e, "a name or element to assign to", "an expression");
  }

  void assign(const Expr& target, Value v) {
    switch (target.kind) {
      case ExprKind::kName: bind(target.text, std::move(v)); return;
      case ExprKind::kTuple: case ExprKind::kList: {
        const std::size_t n = target.items.size();
        std::vector<Value> parts;
        if (v.is_list()) {
          parts = v.as_list();
        } else if (v.is_array() && v.ndim() == 1) {
          for (Eigen::Index i = 0; i < v.array().rows(); ++i) parts.push_back(Value::number(v.array()(i, 0)));
        } else {
          fail(target, std::to_string(n) + " values to unpack", v.describe());
        }
        if (parts.size() != n)
          fail(target, std::to_string(n) + " values to unpack", std::to_string(parts.size()) + " values");
        for (std::size_t k = 0; k < n; ++k) assign(*target.items[k], std::move(parts[k]));
        return;
      }
      case ExprKind::kSubscript: {
        if (v.nesting() > 0) {
          // Storing a container into a container: raise the nesting bound of every container on the path.
          std::vector<const Expr*> path;
          for (const Expr* t = &target; t->kind == ExprKind::kSubscript; t = t->items[0].get()) path.push_back(t);
          for (std::size_t k = 0; k < path.size(); ++k) {
            const int depth = static_cast<int>(k) + 1 + v.nesting();
            check_nesting(depth, target);
            ref(*path[k]->items[0])->raise_nesting(depth);
          }
        }
        Value* container = ref(*target.items[0]);
        Value key;
        bool has_key = false;
        const std::vector<IndexItem> items = index_items(target, *container, &key, &has_key);
        try {
          index_write(*container, items, has_key ? &key : nullptr, v);
        } catch (const ArgumentError& a) {
          throw LangError(step(), target.line, target.column, a.expected, a.found, a.hint);
        }
        return;
      }
      default: fail(target, "a name or element to assign to", "an expression");
    }
  }

  void exec(const Stmt& s) {
    tick(s.line, s.column, 1);
    switch (s.kind) {
      case StmtKind::kAssign: {
        Value v = eval(*s.value);
        for (std::size_t k = 0; k < s.targets.size(); ++k) assign(*s.targets[k], k + 1 < s.targets.size() ? v : std::move(v));
        return;
      }
      case StmtKind::kAugAssign: {
        const Expr& target = *s.targets[0];
        const Value current = eval(target);
        const Value rhs = eval(*s.value);
        Value r;
        try {
          if (s.binop == BinOp::kMatMul) tick(s.line, s.column, matmul_cost(current, rhs));
          r = arithmetic(static_cast<int>(s.binop), current, rhs);
        } catch (const ArgumentError& a) {
          throw LangError(step(), s.line, s.column, a.expected, a.found, a.hint);
        }
        charge(r, *s.value);
        assign(target, std::move(r));
        return;
      }
      case StmtKind::kIf: {
        bool t;
        try {
          t = truthy(eval(*s.value));
        } catch (const ArgumentError& a) {
          throw LangError(step(), s.value->line, s.value->column, a.expected, a.found, a.hint);
        }
        exec_block(t ? s.body : s.orelse);
        return;
      }
      case StmtKind::kFor: {
        for (long long i = s.range_start; s.range_step > 0 ? i < s.range_stop : i > s.range_stop; i += s.range_step) {
          tick(s.line, s.column, 1);
          bind(s.name, Value::number(static_cast<double>(i)));
          exec_block(s.body);
          if (frame_ && frame_->returned) return;
        }
        return;
      }
      case StmtKind::kDef: {
        auto f = std::make_shared<FunctionDef>();
        f->program = p_;
        f->def = &s;
        for (const auto& d : s.defaults) f->defaults.push_back(eval(*d));
        bind(s.name, Value::function(std::move(f)));
        return;
      }
      case StmtKind::kReturn:
        if (!frame_) fail(s.line, s.column, "return inside a def", "return at top level");
        frame_->result = s.value ? eval(*s.value) : Value::none();
        frame_->returned = true;
        return;
      case StmtKind::kImport: case StmtKind::kPass: return;
    }
  }

  std::shared_ptr<const ProgramImpl> p_;
  Environment* top_;
  const Environment& g_;
  Budget& b_;
  Frame* frame_;
};

}  // namespace

const std::string& Program::step() const { return impl_->module.step; }
const Module& Program::module() const { return impl_->module; }

std::vector<std::string> Program::functions() const {
  std::vector<std::string> out;
  for (const auto& s : impl_->module.body)
    if (s->kind == StmtKind::kDef) out.push_back(s->name);
  return out;
}

std::vector<std::string> Program::parameters(const std::string& function) const {
  for (const auto& s : impl_->module.body)
    if (s->kind == StmtKind::kDef && s->name == function) return s->params;
  throw InputError("step \"" + step() + "\": no function \"" + function + "\"; defined: " + join_names(functions()));
}

std::vector<std::string> Program::top_level_names() const {
  std::vector<std::string> out;
  auto add = [&](const std::string& n) {
    if (std::find(out.begin(), out.end(), n) == out.end()) out.push_back(n);
  };
  std::function<void(const Expr&)> targets = [&](const Expr& t) {
    if (t.kind == ExprKind::kName) add(t.text);
    if (t.kind == ExprKind::kTuple || t.kind == ExprKind::kList)
      for (const auto& x : t.items) targets(*x);
  };
  std::function<void(const std::vector<StmtPtr>&)> walk = [&](const std::vector<StmtPtr>& body) {
    for (const auto& s : body) {
      if (s->kind == StmtKind::kAssign)
        for (const auto& t : s->targets) targets(*t);
      if (s->kind == StmtKind::kDef || s->kind == StmtKind::kFor) add(s->name);
      if (s->kind == StmtKind::kIf || s->kind == StmtKind::kFor) {
        walk(s->body);
        walk(s->orelse);
      }
    }
  };
  walk(impl_->module.body);
  return out;
}

Program compile(const std::string& source, const std::string& step, const Builtins& builtins,
                const CompileOptions& options) {
  auto impl = std::make_shared<detail::ProgramImpl>();
  impl->module = parse_module(source, step);
  impl->builtins = builtins;
  impl->limits = options.limits;
  impl->info = check(impl->module, builtins, options);
  for (const auto& [name, fn] : builtins.functions) {
    auto f = std::make_shared<NativeFunction>(fn);
    if (f->name.empty()) f->name = name;
    impl->natives[name] = Value::native(std::move(f));
  }
  Program p;
  p.impl_ = std::move(impl);
  return p;
}

Environment run(const Program& program, Environment globals) {
  Budget budget{program.impl_->limits};
  Interp interp(program.impl_, &globals, globals, budget, nullptr);
  interp.exec_block(program.impl_->module.body);
  return globals;
}

Value call(const Program& program, const Environment& globals, const std::string& function, std::vector<Value> args,
           std::vector<std::pair<std::string, Value>> kwargs) {
  const Value* fn = globals.find(function);
  const Stmt* def = nullptr;
  for (const auto& s : program.impl_->module.body)
    if (s->kind == StmtKind::kDef && s->name == function) def = s.get();
  if (!def)
    throw LangError(program.step(), 1, 1, "a def named \"" + function + "\" in this step",
                    program.functions().empty() ? "no def" : "defs " + join_names(program.functions()),
                    did_you_mean(function, program.functions()));
  Value f;
  if (fn && fn->as_function() && fn->as_function()->def == def) {
    f = *fn;
  } else {  // the program has not been run in this environment: a def without defaults needs no run
    if (!def->defaults.empty())
      throw LangError(program.step(), def->line, def->column, "run() of the step before calling \"" + function + "\"",
                      "a def with default values that were never evaluated");
    auto fd = std::make_shared<FunctionDef>();
    fd->program = program.impl_;
    fd->def = def;
    f = Value::function(std::move(fd));
  }
  Budget budget{program.impl_->limits};
  Environment dummy;
  Interp interp(program.impl_, &dummy, globals, budget, nullptr);
  CallArgs a;
  a.positional = std::move(args);
  a.keywords = std::move(kwargs);
  return interp.call_function(f, std::move(a), def->line, def->column);
}

Value call_value(const Value& function, const Environment& globals, std::vector<Value> args,
                 std::vector<std::pair<std::string, Value>> kwargs, const Limits& limits) {
  if (!function.is_callable()) throw InputError("call_value: expected a function, found " + function.describe());
  CallArgs a;
  a.positional = std::move(args);
  a.keywords = std::move(kwargs);
  Budget budget{limits};
  if (function.as_function()) {
    const auto& prog = function.as_function()->program;
    Environment dummy;
    Interp interp(prog, &dummy, globals, budget, nullptr);
    return interp.call_function(function, std::move(a), function.as_function()->def->line,
                                function.as_function()->def->column);
  }
  auto impl = std::make_shared<detail::ProgramImpl>();
  impl->module.step = function.as_native()->name;
  Environment dummy;
  Interp interp(impl, &dummy, globals, budget, nullptr);
  return interp.call_function(function, std::move(a), 1, 1);
}

}  // namespace mcv::lang
