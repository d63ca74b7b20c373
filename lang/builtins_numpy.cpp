#include "lang/builtins_numpy.h"

#include <Eigen/LU>
#include <cmath>
#include <limits>

#include "lang/ast.h"
#include "lang/evaluator.h"

namespace mcv::lang {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

[[noreturn]] void bad(std::string expected, std::string found, std::string hint = "") {
  throw ArgumentError{std::move(expected), std::move(found), std::move(hint)};
}

void check_size(double elements, const std::string& what) {
  if (!(elements <= static_cast<double>(kMaxArrayElements)))
    bad(what + " with at most " + std::to_string(kMaxArrayElements) + " elements",
        format_number(elements) + " elements");
}

// Logical 2-D view used by broadcasting: scalars (1, 1), 1-D (n,) as a row (1, n), 2-D as is.
struct View {
  int ndim;
  Index rows, cols;
  const MatrixXd* data;
  double scalar;
  double at(Index r, Index c) const {
    if (ndim == 0) return scalar;
    if (ndim == 1) return (*data)(cols == 1 ? 0 : c, 0);
    return (*data)(rows == 1 ? 0 : r, cols == 1 ? 0 : c);
  }
};

View view_of(const Value& v) {
  if (v.is_scalar()) return {0, 1, 1, nullptr, v.as_number()};
  if (v.ndim() == 1) return {1, 1, v.array().rows(), &v.array(), 0.0};
  return {2, v.array().rows(), v.array().cols(), &v.array(), 0.0};
}

Value from_rows(int ndim, const MatrixXd& m) {
  if (ndim == 0) return Value::number(m(0, 0));
  if (ndim == 1) return Value::vector(m.row(0).transpose());
  return Value::matrix(m);
}

template <typename F>
Value broadcast(const Value& a0, const Value& b0, const std::string& op, F f) {
  const Value a = as_array(a0, "the left operand of " + op);
  const Value b = as_array(b0, "the right operand of " + op);
  const View va = view_of(a), vb = view_of(b);
  auto dim = [&](Index x, Index y) {
    if (x == y || y == 1) return x;
    if (x == 1) return y;
    bad("operands of " + op + " with shapes that broadcast (equal sizes, or 1, counted from the right)",
        "shapes " + (a.is_array() ? a.shape_text() : std::string("()")) + " and " +
            (b.is_array() ? b.shape_text() : std::string("()")));
  };
  const Index rows = dim(va.rows, vb.rows), cols = dim(va.cols, vb.cols);
  const int ndim = std::max(va.ndim, vb.ndim);
  check_size(static_cast<double>(rows) * static_cast<double>(cols), "the result of " + op);
  MatrixXd out(rows, cols);
  for (Index r = 0; r < rows; ++r)
    for (Index c = 0; c < cols; ++c) out(r, c) = f(va.at(r, c), vb.at(r, c));
  return from_rows(ndim, out);
}

template <typename F>
Value unary(const Value& x0, const std::string& name, F f) {
  const Value x = as_array(x0, "the argument of " + name);
  if (x.is_scalar()) return Value::number(f(x.as_number()));
  MatrixXd m = x.array().unaryExpr(f);
  return x.ndim() == 1 ? Value::vector(m.col(0)) : Value::matrix(m);
}

double py_floordiv(double a, double b) { return std::floor(a / b); }
double py_mod(double a, double b) {
  if (b == 0.0) return kNaN;
  double r = std::fmod(a, b);
  if (r != 0.0 && ((r < 0) != (b < 0))) r += b;
  return r;
}
double nan_min(double a, double b) { return (std::isnan(a) || std::isnan(b)) ? kNaN : (b < a ? b : a); }
double nan_max(double a, double b) { return (std::isnan(a) || std::isnan(b)) ? kNaN : (b > a ? b : a); }
double sign_of(double x) { return std::isnan(x) ? kNaN : (x > 0 ? 1.0 : (x < 0 ? -1.0 : 0.0)); }

long long integer(const Value& v, const std::string& what) {
  if (!v.is_scalar()) bad(what + " as an integer", v.describe());
  const double x = v.as_number();
  if (x != std::floor(x) || std::fabs(x) > 1e15) bad(what + " as an integer", v.describe());
  return static_cast<long long>(x);
}

const Value& arg(const CallArgs& a, std::size_t i, const std::string& name, const std::string& fn) {
  const Value* v = a.get(i, name);
  if (!v) bad(fn + " with argument \"" + name + "\"", "no value for it");
  return *v;
}

// Shape argument of zeros/ones/reshape: n, (n,), (r, c) or [r, c]; -1 allowed when allow_infer.
std::vector<long long> shape_arg(const Value& s, const std::string& fn, bool allow_infer = false) {
  std::vector<long long> dims;
  if (s.is_scalar()) {
    dims.push_back(integer(s, fn + " size"));
  } else if (s.is_list()) {
    for (const auto& d : s.as_list()) dims.push_back(integer(d, fn + " size"));
  } else {
    bad(fn + " shape as n or (rows, cols)", s.describe());
  }
  if (dims.empty() || dims.size() > 2)
    bad(fn + " shape with 1 or 2 dimensions", std::to_string(dims.size()) + " dimensions",
        "the language has 1-D and 2-D arrays only");
  for (long long d : dims)
    if (d < 0 && !(allow_infer && d == -1)) bad(fn + " sizes >= 0", std::to_string(d));
  double total = 1;
  for (long long d : dims) total *= static_cast<double>(std::max(d, 1LL));
  check_size(total, fn + " result");
  return dims;
}

Value filled(const std::vector<long long>& dims, double x) {
  if (dims.size() == 1) return Value::vector(VectorXd::Constant(dims[0], x));
  return Value::matrix(MatrixXd::Constant(dims[0], dims[1], x));
}

// numpy atleast_1d / atleast_2d of one item of a stacking sequence.
Value at_least(const Value& v, int nd, const std::string& what) {
  Value a = as_array(v, what);
  if (a.is_scalar()) a = Value::vector(VectorXd::Constant(1, a.as_number()));
  if (nd == 2 && a.ndim() == 1) a = Value::matrix(a.array().transpose());
  return a;
}

std::vector<Value> sequence(const Value& seq, const std::string& fn) {
  if (!seq.is_list()) bad(fn + " of a list or tuple of arrays, e.g. " + fn + "([a, b])", seq.describe());
  if (seq.as_list().empty()) bad(fn + " of at least one array", "an empty list");
  return seq.as_list();
}

Value concat(const std::vector<Value>& items, int axis, const std::string& fn) {
  const int nd = items[0].ndim();
  double total = 0;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (items[i].ndim() != nd)
      bad(fn + " of arrays with the same number of dimensions", "item 0 has " + std::to_string(nd) +
                                                                      " and item " + std::to_string(i) + " has " +
                                                                      std::to_string(items[i].ndim()));
    total += static_cast<double>(items[i].size());
  }
  check_size(total, fn + " result");
  if (nd == 1) {
    if (axis != 0) bad(fn + " of 1-D arrays along axis 0", "axis " + std::to_string(axis));
    Index n = 0;
    for (const auto& it : items) n += it.array().rows();
    VectorXd out(n);
    Index at = 0;
    for (const auto& it : items) {
      out.segment(at, it.array().rows()) = it.array().col(0);
      at += it.array().rows();
    }
    return Value::vector(out);
  }
  if (axis != 0 && axis != 1 && axis != -1 && axis != -2)
    bad(fn + " along axis 0 or 1", "axis " + std::to_string(axis));
  const bool rows = axis == 0 || axis == -2;
  Index n = 0;
  for (std::size_t i = 0; i < items.size(); ++i) {
    const MatrixXd& m = items[i].array();
    const Index other = rows ? m.cols() : m.rows();
    const Index other0 = rows ? items[0].array().cols() : items[0].array().rows();
    if (other != other0)
      bad(fn + " of arrays whose " + (rows ? "column" : "row") + " counts match",
          "shapes " + items[0].shape_text() + " and " + items[i].shape_text() + " (item " + std::to_string(i) + ")");
    n += rows ? m.rows() : m.cols();
  }
  const MatrixXd& m0 = items[0].array();
  MatrixXd out = rows ? MatrixXd(n, m0.cols()) : MatrixXd(m0.rows(), n);
  Index at = 0;
  for (const auto& it : items) {
    const MatrixXd& m = it.array();
    if (rows) {
      out.middleRows(at, m.rows()) = m;
      at += m.rows();
    } else {
      out.middleCols(at, m.cols()) = m;
      at += m.cols();
    }
  }
  return Value::matrix(out);
}

Value reduce(const Value& x0, const CallArgs& a, const std::string& fn, bool mean) {
  const Value x = as_array(x0, fn + " argument");
  if (x.is_scalar()) return Value::number(x.as_number());
  const Value* ax = a.keyword("axis");
  if (!ax && a.positional.size() > 1) ax = &a.positional[1];
  const MatrixXd& m = x.array();
  const double n = static_cast<double>(m.size());
  if (!ax || ax->is_none()) return Value::number(mean ? m.sum() / n : m.sum());
  const long long axis = integer(*ax, fn + " axis");
  if (x.ndim() == 1) {
    if (axis != 0 && axis != -1) bad(fn + " axis 0 of a 1-D array", "axis " + std::to_string(axis));
    return Value::number(mean ? m.sum() / n : m.sum());
  }
  if (axis == 0 || axis == -2) {
    VectorXd s = m.colwise().sum().transpose();
    if (mean) s /= static_cast<double>(m.rows());
    return Value::vector(s);
  }
  if (axis == 1 || axis == -1) {
    VectorXd s = m.rowwise().sum();
    if (mean) s /= static_cast<double>(m.cols());
    return Value::vector(s);
  }
  bad(fn + " axis 0 or 1", "axis " + std::to_string(axis));
}

Value min_max(const CallArgs& a, bool is_max) {
  const std::string fn = is_max ? "max" : "min";
  std::vector<double> items;
  if (a.positional.size() == 1) {
    const Value& x = a.positional[0];
    if (x.is_list()) {
      for (const auto& it : x.as_list()) items.push_back(it.to_number(fn + " item"));
    } else if (x.is_array() && x.ndim() == 1) {
      for (Index i = 0; i < x.array().rows(); ++i) items.push_back(x.array()(i, 0));
    } else {
      bad(fn + " of a list or 1-D array, or of two or more numbers", x.describe(),
          x.is_array() ? "use np." + std::string(is_max ? "max" : "min") + " / np.maximum for 2-D arrays" : "");
    }
  } else {
    for (std::size_t i = 0; i < a.positional.size(); ++i)
      items.push_back(a.positional[i].to_number(fn + " argument " + std::to_string(i + 1)));
  }
  if (items.empty()) bad(fn + " of a non-empty sequence", "an empty sequence");
  double best = items[0];
  for (double v : items)
    if (is_max ? v > best : v < best) best = v;
  return Value::number(best);
}

double parse_number_text(const std::string& s, const std::string& fn) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  while (end && (*end == ' ' || *end == '\n' || *end == '\t')) ++end;
  if (s.empty() || !end || *end != '\0') bad(fn + " of a number or numeric text", "\"" + s + "\"");
  return v;
}

using Table = std::map<std::string, NativeFunction>;

void add(Table& t, const std::string& name, int min_args, int max_args, std::vector<std::string> params,
         std::vector<std::string> kws, NativeFn fn) {
  t[name] = NativeFunction{shown_name(name), min_args, max_args, std::move(params), std::move(kws), std::move(fn)};
}

void add_unary(Table& t, const std::string& key, const std::string& shown, double (*f)(double)) {
  add(t, key, 1, 1, {"x"}, {}, [shown, f](const CallArgs& a) { return unary(a.positional[0], shown, f); });
}

void add_math(Table& t, const std::string& name, double (*f)(double)) {
  const std::string shown = "math." + name;
  add(t, "math." + name, 1, 1, {"x"}, {}, [shown, f](const CallArgs& a) {
    return Value::number(f(a.positional[0].to_number(shown + " argument")));
  });
}

Table make_table() {
  Table t;
  // ---- numpy: construction ----
  add(t, "numpy.array", 1, 1, {"object"}, {"dtype", "copy"}, [](const CallArgs& a) {
    if (const Value* dt = a.keyword("dtype")) {
      const bool ok = (dt->is_string() && (dt->as_string() == "float64" || dt->as_string() == "float" ||
                                           dt->as_string() == "double")) ||
                      (dt->as_native() && dt->as_native()->name == "float");
      if (!ok) bad("dtype float or np.float64 (arrays are float64)", dt->describe());
    }
    return as_array(a.positional[0], "np.array argument");
  });
  t["numpy.asarray"] = t["numpy.array"];
  t["numpy.asarray"].name = "np.asarray";
  add(t, "numpy.zeros", 1, 1, {"shape"}, {"dtype"}, [](const CallArgs& a) {
    return filled(shape_arg(arg(a, 0, "shape", "np.zeros"), "np.zeros"), 0.0);
  });
  add(t, "numpy.ones", 1, 1, {"shape"}, {"dtype"}, [](const CallArgs& a) {
    return filled(shape_arg(arg(a, 0, "shape", "np.ones"), "np.ones"), 1.0);
  });
  add(t, "numpy.full", 2, 2, {"shape", "fill_value"}, {"dtype"}, [](const CallArgs& a) {
    return filled(shape_arg(a.positional[0], "np.full"), a.positional[1].to_number("np.full fill value"));
  });
  auto like = [](double x) {
    return [x](const CallArgs& a) {
      const Value v = as_array(a.positional[0], "argument");
      if (v.is_scalar()) return Value::number(x);
      return v.ndim() == 1 ? Value::vector(VectorXd::Constant(v.array().rows(), x))
                           : Value::matrix(MatrixXd::Constant(v.array().rows(), v.array().cols(), x));
    };
  };
  add(t, "numpy.zeros_like", 1, 1, {"a"}, {"dtype"}, like(0.0));
  add(t, "numpy.ones_like", 1, 1, {"a"}, {"dtype"}, like(1.0));
  add(t, "numpy.eye", 1, 2, {"N", "M"}, {"dtype"}, [](const CallArgs& a) {
    const long long n = integer(arg(a, 0, "N", "np.eye"), "np.eye size");
    const Value* mv = a.get(1, "M");
    const long long m = mv && !mv->is_none() ? integer(*mv, "np.eye columns") : n;
    if (n < 0 || m < 0) bad("np.eye sizes >= 0", std::to_string(std::min(n, m)));
    check_size(static_cast<double>(std::max(n, 1LL)) * static_cast<double>(std::max(m, 1LL)), "np.eye result");
    return Value::matrix(MatrixXd::Identity(n, m));
  });
  add(t, "numpy.identity", 1, 1, {"n"}, {"dtype"}, [](const CallArgs& a) {
    const long long n = integer(a.positional[0], "np.identity size");
    if (n < 0) bad("np.identity size >= 0", std::to_string(n));
    check_size(static_cast<double>(std::max(n, 1LL)) * static_cast<double>(std::max(n, 1LL)), "np.identity result");
    return Value::matrix(MatrixXd::Identity(n, n));
  });
  add(t, "numpy.diag", 1, 1, {"v"}, {}, [](const CallArgs& a) {
    const Value v = as_array(a.positional[0], "np.diag argument");
    if (v.is_scalar()) bad("np.diag of a 1-D or 2-D array", v.describe());
    if (v.ndim() == 1) {
      check_size(static_cast<double>(v.size()) * static_cast<double>(v.size()), "np.diag result");
      return Value::matrix(v.array().col(0).asDiagonal());
    }
    return Value::vector(v.array().diagonal());
  });
  // ---- numpy: combination ----
  add(t, "numpy.concatenate", 1, 2, {"arrays", "axis"}, {}, [](const CallArgs& a) {
    std::vector<Value> items;
    for (const auto& it : sequence(a.positional[0], "np.concatenate")) {
      Value v = as_array(it, "np.concatenate item");
      if (v.is_scalar()) bad("np.concatenate of arrays", "a number", "wrap numbers in a list: [x]");
      items.push_back(v);
    }
    const Value* ax = a.get(1, "axis");
    return concat(items, ax ? static_cast<int>(integer(*ax, "np.concatenate axis")) : 0, "np.concatenate");
  });
  add(t, "numpy.hstack", 1, 1, {"tup"}, {}, [](const CallArgs& a) {
    std::vector<Value> items;
    for (const auto& it : sequence(a.positional[0], "np.hstack")) items.push_back(at_least(it, 1, "np.hstack item"));
    return concat(items, items[0].ndim() == 1 ? 0 : 1, "np.hstack");
  });
  add(t, "numpy.vstack", 1, 1, {"tup"}, {}, [](const CallArgs& a) {
    std::vector<Value> items;
    for (const auto& it : sequence(a.positional[0], "np.vstack")) items.push_back(at_least(it, 2, "np.vstack item"));
    return concat(items, 0, "np.vstack");
  });
  add(t, "numpy.dot", 2, 2, {"a", "b"}, {}, [](const CallArgs& a) {
    if (a.positional[0].is_scalar() || a.positional[1].is_scalar())
      return arithmetic(static_cast<int>(BinOp::kMul), a.positional[0], a.positional[1]);
    return matmul(a.positional[0], a.positional[1]);
  });
  add(t, "numpy.matmul", 2, 2, {"a", "b"}, {}, [](const CallArgs& a) { return matmul(a.positional[0], a.positional[1]); });
  add(t, "numpy.transpose", 1, 1, {"a"}, {}, [](const CallArgs& a) {
    const Value v = as_array(a.positional[0], "np.transpose argument");
    if (v.is_array() && v.ndim() == 2) return Value::matrix(v.array().transpose());
    return v;
  });
  add(t, "numpy.reshape", 2, 2, {"a", "newshape"}, {}, [](const CallArgs& a) {
    const Value v = as_array(a.positional[0], "np.reshape argument");
    std::vector<long long> dims = shape_arg(a.positional[1], "np.reshape", true);
    const long long n = v.is_scalar() ? 1 : static_cast<long long>(v.size());
    long long known = 1;
    int infer = -1;
    for (std::size_t i = 0; i < dims.size(); ++i) {
      if (dims[i] == -1) {
        if (infer >= 0) bad("np.reshape with at most one -1", "two");
        infer = static_cast<int>(i);
      } else {
        known *= dims[i];
      }
    }
    if (infer >= 0) dims[infer] = known == 0 ? 0 : n / known;
    long long total = 1;
    for (long long d : dims) total *= d;
    if (total != n) bad("np.reshape to a shape with " + std::to_string(n) + " elements", std::to_string(total) + " elements");
    // numpy order is row-major: flatten rows first.
    VectorXd flat(n);
    if (v.is_scalar()) {
      flat(0) = v.as_number();
    } else if (v.ndim() == 1) {
      flat = v.array().col(0);
    } else {
      Index k = 0;
      for (Index r = 0; r < v.array().rows(); ++r)
        for (Index c = 0; c < v.array().cols(); ++c) flat(k++) = v.array()(r, c);
    }
    if (dims.size() == 1) return Value::vector(flat);
    MatrixXd m(dims[0], dims[1]);
    Index k = 0;
    for (Index r = 0; r < m.rows(); ++r)
      for (Index c = 0; c < m.cols(); ++c) m(r, c) = flat(k++);
    return Value::matrix(m);
  });
  add(t, "numpy.cross", 2, 2, {"a", "b"}, {}, [](const CallArgs& a) {
    const VectorXd x = a.positional[0].to_vector("np.cross first argument");
    const VectorXd y = a.positional[1].to_vector("np.cross second argument");
    if (x.size() != 3 || y.size() != 3)
      bad("np.cross of two 3-vectors", "lengths " + std::to_string(x.size()) + " and " + std::to_string(y.size()));
    return Value::vector(Eigen::Vector3d(x).cross(Eigen::Vector3d(y)));
  });
  add(t, "numpy.outer", 2, 2, {"a", "b"}, {}, [](const CallArgs& a) {
    const VectorXd x = a.positional[0].to_vector("np.outer first argument");
    const VectorXd y = a.positional[1].to_vector("np.outer second argument");
    check_size(static_cast<double>(x.size()) * static_cast<double>(y.size()), "np.outer result");
    return Value::matrix(x * y.transpose());
  });
  // ---- numpy: linear algebra ----
  add(t, "numpy.linalg.norm", 1, 1, {"x"}, {}, [](const CallArgs& a) {
    const Value v = as_array(a.positional[0], "np.linalg.norm argument");
    if (v.is_scalar()) return Value::number(std::fabs(v.as_number()));
    return Value::number(v.array().norm());  // 2-norm of a vector, Frobenius norm of a matrix
  });
  add(t, "numpy.linalg.inv", 1, 1, {"a"}, {}, [](const CallArgs& a) {
    const Value v = as_array(a.positional[0], "np.linalg.inv argument");
    if (!v.is_array() || v.ndim() != 2 || v.array().rows() != v.array().cols())
      bad("np.linalg.inv of a square matrix", v.describe());
    Eigen::FullPivLU<MatrixXd> lu(v.array());
    if (!lu.isInvertible()) bad("np.linalg.inv of an invertible matrix", "a singular matrix");
    return Value::matrix(lu.inverse());
  });
  add(t, "numpy.linalg.solve", 2, 2, {"a", "b"}, {}, [](const CallArgs& a) {
    const Value m = as_array(a.positional[0], "np.linalg.solve matrix");
    const Value b = as_array(a.positional[1], "np.linalg.solve right-hand side");
    if (!m.is_array() || m.ndim() != 2 || m.array().rows() != m.array().cols())
      bad("np.linalg.solve with a square matrix", m.describe());
    if (!b.is_array() || b.array().rows() != m.array().rows())
      bad("np.linalg.solve right-hand side with " + std::to_string(m.array().rows()) + " rows", b.describe());
    Eigen::FullPivLU<MatrixXd> lu(m.array());
    if (!lu.isInvertible()) bad("np.linalg.solve with an invertible matrix", "a singular matrix");
    const MatrixXd x = lu.solve(b.array());
    return b.ndim() == 1 ? Value::vector(x.col(0)) : Value::matrix(x);
  });
  // ---- numpy: elementwise ----
  add(t, "numpy.clip", 3, 3, {"a", "a_min", "a_max"}, {}, [](const CallArgs& a) {
    const Value lo = broadcast(a.positional[0], a.positional[1], "np.clip", nan_max);
    return broadcast(lo, a.positional[2], "np.clip", nan_min);
  });
  add(t, "numpy.maximum", 2, 2, {"x1", "x2"}, {}, [](const CallArgs& a) {
    return broadcast(a.positional[0], a.positional[1], "np.maximum", nan_max);
  });
  add(t, "numpy.minimum", 2, 2, {"x1", "x2"}, {}, [](const CallArgs& a) {
    return broadcast(a.positional[0], a.positional[1], "np.minimum", nan_min);
  });
  add(t, "numpy.arctan2", 2, 2, {"x1", "x2"}, {}, [](const CallArgs& a) {
    return broadcast(a.positional[0], a.positional[1], "np.arctan2", [](double y, double x) { return std::atan2(y, x); });
  });
  add(t, "numpy.hypot", 2, 2, {"x1", "x2"}, {}, [](const CallArgs& a) {
    return broadcast(a.positional[0], a.positional[1], "np.hypot", [](double x, double y) { return std::hypot(x, y); });
  });
  add(t, "numpy.power", 2, 2, {"x1", "x2"}, {}, [](const CallArgs& a) {
    return broadcast(a.positional[0], a.positional[1], "np.power", [](double x, double y) { return std::pow(x, y); });
  });
  const std::pair<const char*, double (*)(double)> kUnary[] = {
      {"sin", [](double x) { return std::sin(x); }},     {"cos", [](double x) { return std::cos(x); }},
      {"tan", [](double x) { return std::tan(x); }},     {"arcsin", [](double x) { return std::asin(x); }},
      {"arccos", [](double x) { return std::acos(x); }}, {"arctan", [](double x) { return std::atan(x); }},
      {"sinh", [](double x) { return std::sinh(x); }},   {"cosh", [](double x) { return std::cosh(x); }},
      {"tanh", [](double x) { return std::tanh(x); }},   {"sqrt", [](double x) { return std::sqrt(x); }},
      {"exp", [](double x) { return std::exp(x); }},     {"log", [](double x) { return std::log(x); }},
      {"abs", [](double x) { return std::fabs(x); }},    {"absolute", [](double x) { return std::fabs(x); }},
      {"fabs", [](double x) { return std::fabs(x); }},   {"sign", sign_of},
      {"floor", [](double x) { return std::floor(x); }}, {"ceil", [](double x) { return std::ceil(x); }},
      {"deg2rad", [](double x) { return x * M_PI / 180.0; }}, {"rad2deg", [](double x) { return x * 180.0 / M_PI; }},
      {"radians", [](double x) { return x * M_PI / 180.0; }}, {"degrees", [](double x) { return x * 180.0 / M_PI; }},
  };
  for (const auto& [name, f] : kUnary) add_unary(t, std::string("numpy.") + name, std::string("np.") + name, f);
  add(t, "numpy.sum", 1, 2, {"a", "axis"}, {}, [](const CallArgs& a) { return reduce(a.positional[0], a, "np.sum", false); });
  add(t, "numpy.mean", 1, 2, {"a", "axis"}, {}, [](const CallArgs& a) { return reduce(a.positional[0], a, "np.mean", true); });
  auto any_all = [](bool all) {
    return [all](const CallArgs& a) {
      const Value v = as_array(a.positional[0], all ? "np.all argument" : "np.any argument");
      if (v.is_scalar()) return Value::boolean(v.as_number() != 0.0);
      bool r = all;
      for (Index i = 0; i < v.array().size(); ++i) {
        const bool nz = v.array().data()[i] != 0.0;
        r = all ? (r && nz) : (r || nz);
      }
      return Value::boolean(r);
    };
  };
  add(t, "numpy.all", 1, 1, {"a"}, {}, any_all(true));
  add(t, "numpy.any", 1, 1, {"a"}, {}, any_all(false));
  auto np_minmax = [](bool is_max) {
    return [is_max](const CallArgs& a) {
      const Value v = as_array(a.positional[0], is_max ? "np.max argument" : "np.min argument");
      if (v.is_scalar()) return v;
      if (v.size() == 0) bad("a non-empty array", "an empty array");
      return Value::number(is_max ? v.array().maxCoeff() : v.array().minCoeff());
    };
  };
  add(t, "numpy.max", 1, 1, {"a"}, {}, np_minmax(true));
  add(t, "numpy.amax", 1, 1, {"a"}, {}, np_minmax(true));
  add(t, "numpy.min", 1, 1, {"a"}, {}, np_minmax(false));
  add(t, "numpy.amin", 1, 1, {"a"}, {}, np_minmax(false));

  // ---- math ----
  const std::pair<const char*, double (*)(double)> kMath[] = {
      {"sin", [](double x) { return std::sin(x); }},   {"cos", [](double x) { return std::cos(x); }},
      {"tan", [](double x) { return std::tan(x); }},   {"asin", [](double x) { return std::asin(x); }},
      {"acos", [](double x) { return std::acos(x); }}, {"atan", [](double x) { return std::atan(x); }},
      {"sinh", [](double x) { return std::sinh(x); }}, {"cosh", [](double x) { return std::cosh(x); }},
      {"tanh", [](double x) { return std::tanh(x); }}, {"sqrt", [](double x) { return std::sqrt(x); }},
      {"exp", [](double x) { return std::exp(x); }},   {"log", [](double x) { return std::log(x); }},
      {"fabs", [](double x) { return std::fabs(x); }}, {"floor", [](double x) { return std::floor(x); }},
      {"ceil", [](double x) { return std::ceil(x); }}, {"degrees", [](double x) { return x * 180.0 / M_PI; }},
      {"radians", [](double x) { return x * M_PI / 180.0; }},
  };
  for (const auto& [name, f] : kMath) add_math(t, name, f);
  add(t, "math.atan2", 2, 2, {"y", "x"}, {}, [](const CallArgs& a) {
    return Value::number(std::atan2(a.positional[0].to_number("math.atan2 y"), a.positional[1].to_number("math.atan2 x")));
  });
  add(t, "math.hypot", 2, 2, {"x", "y"}, {}, [](const CallArgs& a) {
    return Value::number(std::hypot(a.positional[0].to_number("math.hypot x"), a.positional[1].to_number("math.hypot y")));
  });
  add(t, "math.copysign", 2, 2, {"x", "y"}, {}, [](const CallArgs& a) {
    return Value::number(std::copysign(a.positional[0].to_number("math.copysign x"),
                                       a.positional[1].to_number("math.copysign y")));
  });
  add(t, "math.isnan", 1, 1, {"x"}, {}, [](const CallArgs& a) {
    return Value::boolean(std::isnan(a.positional[0].to_number("math.isnan argument")));
  });
  add(t, "math.isfinite", 1, 1, {"x"}, {}, [](const CallArgs& a) {
    return Value::boolean(std::isfinite(a.positional[0].to_number("math.isfinite argument")));
  });

  // ---- Python builtins ----
  add(t, "len", 1, 1, {"obj"}, {}, [](const CallArgs& a) {
    const Value& v = a.positional[0];
    switch (v.kind()) {
      case Value::Kind::kList: return Value::number(static_cast<double>(v.as_list().size()));
      case Value::Kind::kDict: return Value::number(static_cast<double>(v.as_dict().size()));
      case Value::Kind::kString: return Value::number(static_cast<double>(v.as_string().size()));
      case Value::Kind::kArray: return Value::number(static_cast<double>(v.array().rows()));
      default: bad("len of a list, array, dict or string", v.describe());
    }
  });
  add(t, "min", 1, -1, {}, {}, [](const CallArgs& a) { return min_max(a, false); });
  add(t, "max", 1, -1, {}, {}, [](const CallArgs& a) { return min_max(a, true); });
  add(t, "abs", 1, 1, {"x"}, {}, [](const CallArgs& a) {
    return unary(a.positional[0], "abs", [](double x) { return std::fabs(x); });
  });
  add(t, "float", 0, 1, {"x"}, {}, [](const CallArgs& a) {
    if (a.positional.empty()) return Value::number(0.0);
    const Value& v = a.positional[0];
    if (v.is_string()) return Value::number(parse_number_text(v.as_string(), "float"));
    return Value::number(v.to_number("float argument"));
  });
  add(t, "int", 0, 1, {"x"}, {}, [](const CallArgs& a) {
    if (a.positional.empty()) return Value::number(0.0);
    const Value& v = a.positional[0];
    const double x = v.is_string() ? parse_number_text(v.as_string(), "int") : v.to_number("int argument");
    if (!std::isfinite(x)) bad("int of a finite number", format_number(x));
    return Value::number(std::trunc(x));
  });
  add(t, "round", 1, 2, {"number", "ndigits"}, {}, [](const CallArgs& a) {
    const double x = a.positional[0].to_number("round argument");
    const Value* nd = a.get(1, "ndigits");
    if (!nd || nd->is_none()) return Value::number(std::nearbyint(x));  // round half to even, as Python
    const long long n = integer(*nd, "round ndigits");
    const double scale = std::pow(10.0, static_cast<double>(n));
    return Value::number(std::nearbyint(x * scale) / scale);
  });
  add(t, "sum", 1, 2, {"iterable", "start"}, {}, [](const CallArgs& a) {
    const Value& v = a.positional[0];
    const Value* start = a.get(1, "start");
    Value total = start ? *start : Value::number(0.0);
    if (v.is_array()) {
      if (v.ndim() == 1) return arithmetic(static_cast<int>(BinOp::kAdd), total, Value::number(v.array().sum()));
      for (Index r = 0; r < v.array().rows(); ++r)
        total = arithmetic(static_cast<int>(BinOp::kAdd), total, Value::vector(v.array().row(r).transpose()));
      return total;
    }
    if (!v.is_list()) bad("sum of a list or array", v.describe());
    for (const auto& it : v.as_list()) total = arithmetic(static_cast<int>(BinOp::kAdd), total, it);
    return total;
  });
  add(t, "bool", 0, 1, {"x"}, {}, [](const CallArgs& a) {
    return Value::boolean(!a.positional.empty() && truthy(a.positional[0]));
  });
  return t;
}

}  // namespace

std::string shown_name(const std::string& key) {
  if (key.compare(0, 6, "numpy.") == 0) return "np." + key.substr(6);
  return key;
}

const std::map<std::string, NativeFunction>& library_functions() {
  static const Table table = make_table();
  return table;
}

const std::map<std::string, Value>& library_constants() {
  static const std::map<std::string, Value> c = {
      {"numpy.pi", Value::number(M_PI)},
      {"numpy.e", Value::number(M_E)},
      {"numpy.inf", Value::number(std::numeric_limits<double>::infinity())},
      {"numpy.nan", Value::number(kNaN)},
      {"numpy.float64", Value::string("float64")},
      {"math.pi", Value::number(M_PI)},
      {"math.e", Value::number(M_E)},
      {"math.tau", Value::number(2 * M_PI)},
      {"math.inf", Value::number(std::numeric_limits<double>::infinity())},
      {"math.nan", Value::number(kNaN)},
  };
  return c;
}

Value as_array(const Value& v, const std::string& what) {
  if (v.is_scalar()) return Value::number(v.as_number());
  if (v.is_array()) return v;
  if (!v.is_list()) bad(what + " as a number, array or list of numbers", v.describe());
  const Value::List& items = v.as_list();
  if (items.empty()) return Value::vector(VectorXd(0));
  bool nested = false;
  for (const auto& it : items) nested = nested || it.is_list() || it.is_array();
  if (!nested) return Value::vector(v.to_vector(what));
  check_size(static_cast<double>(items.size()), what);
  std::vector<VectorXd> rows;
  for (std::size_t r = 0; r < items.size(); ++r) {
    const Value& it = items[r];
    if (it.is_array() && it.ndim() != 1)
      bad(what + " with at most 2 dimensions", "item " + std::to_string(r) + " is " + it.describe(),
          "the language has 1-D and 2-D arrays only");
    if (it.is_list())
      for (const auto& x : it.as_list())
        if (!x.is_scalar())
          bad(what + " with at most 2 dimensions (rows of numbers)", "row " + std::to_string(r) + " holds " +
                                                                          x.describe());
    if (!it.is_list() && !it.is_array())
      bad(what + " with rows of equal length (every item a list)", "item " + std::to_string(r) + " is " +
                                                                       it.describe());
    rows.push_back(it.to_vector(what));
    if (rows.back().size() != rows.front().size())
      bad(what + " with rows of equal length " + std::to_string(rows.front().size()),
          "row " + std::to_string(r) + " of length " + std::to_string(rows.back().size()));
  }
  check_size(static_cast<double>(rows.size()) * static_cast<double>(rows[0].size()), what);
  MatrixXd m(static_cast<Index>(rows.size()), rows[0].size());
  for (std::size_t r = 0; r < rows.size(); ++r) m.row(static_cast<Index>(r)) = rows[r].transpose();
  return Value::matrix(m);
}

Value arithmetic(int binop, const Value& a, const Value& b) {
  const BinOp op = static_cast<BinOp>(binop);
  const std::string name = std::string("\"") + to_text(op) + "\"";
  if (a.is_scalar() && b.is_scalar()) {
    const double x = a.as_number(), y = b.as_number();
    switch (op) {
      case BinOp::kAdd: return Value::number(x + y);
      case BinOp::kSub: return Value::number(x - y);
      case BinOp::kMul: return Value::number(x * y);
      case BinOp::kDiv:
        if (y == 0.0) bad("a non-zero divisor", "division by zero");
        return Value::number(x / y);
      case BinOp::kFloorDiv:
        if (y == 0.0) bad("a non-zero divisor", "division by zero");
        return Value::number(py_floordiv(x, y));
      case BinOp::kMod:
        if (y == 0.0) bad("a non-zero divisor", "modulo by zero");
        return Value::number(py_mod(x, y));
      case BinOp::kPow: return Value::number(std::pow(x, y));
      case BinOp::kMatMul: break;
    }
  }
  if (op == BinOp::kMatMul) return matmul(a, b);
  if (op == BinOp::kAdd && a.is_string() && b.is_string()) {
    if (a.as_string().size() + b.as_string().size() > static_cast<std::size_t>(kMaxArrayElements))
      bad("strings of at most " + std::to_string(kMaxArrayElements) + " characters", "a longer result");
    return Value::string(a.as_string() + b.as_string());
  }
  if (op == BinOp::kAdd && a.is_list() && b.is_list()) {
    if (a.as_list().size() + b.as_list().size() > static_cast<std::size_t>(kMaxArrayElements))
      bad("lists of at most " + std::to_string(kMaxArrayElements) + " items", "a longer result");
    Value::List out = a.as_list();
    out.insert(out.end(), b.as_list().begin(), b.as_list().end());
    return Value::list(std::move(out));
  }
  const bool numeric_a = a.is_scalar() || a.is_array(), numeric_b = b.is_scalar() || b.is_array();
  if ((numeric_a && numeric_b) || (a.is_array() && b.is_list()) || (a.is_list() && b.is_array())) {
    switch (op) {
      case BinOp::kAdd: return broadcast(a, b, name, [](double x, double y) { return x + y; });
      case BinOp::kSub: return broadcast(a, b, name, [](double x, double y) { return x - y; });
      case BinOp::kMul: return broadcast(a, b, name, [](double x, double y) { return x * y; });
      case BinOp::kDiv: return broadcast(a, b, name, [](double x, double y) { return x / y; });
      case BinOp::kFloorDiv: return broadcast(a, b, name, py_floordiv);
      case BinOp::kMod: return broadcast(a, b, name, py_mod);
      case BinOp::kPow: return broadcast(a, b, name, [](double x, double y) { return std::pow(x, y); });
      case BinOp::kMatMul: break;
    }
  }
  std::string hint;
  if (a.is_list() || b.is_list()) hint = "lists do not do arithmetic; build arrays with np.array([...])";
  bad("numbers or arrays for " + name, a.describe() + " and " + b.describe(), hint);
}

Value matmul(const Value& a0, const Value& b0) {
  const Value a = as_array(a0, "the left operand of \"@\"");
  const Value b = as_array(b0, "the right operand of \"@\"");
  if (a.is_scalar() || b.is_scalar())
    bad("arrays for \"@\"", a.describe() + " and " + b.describe(), "use \"*\" to multiply by a number");
  const MatrixXd& x = a.array();
  const MatrixXd& y = b.array();
  const Index inner_a = a.ndim() == 1 ? x.rows() : x.cols();
  const Index inner_b = y.rows();
  if (inner_a != inner_b)
    bad("operands of \"@\" with matching inner sizes (" + a.shape_text() + " @ " + b.shape_text() + ")",
        std::to_string(inner_a) + " columns against " + std::to_string(inner_b) + " rows");
  if (a.ndim() == 1 && b.ndim() == 1) return Value::number(x.col(0).dot(y.col(0)));
  if (a.ndim() == 2 && b.ndim() == 1) return Value::vector(x * y.col(0));
  if (a.ndim() == 1 && b.ndim() == 2) return Value::vector((x.col(0).transpose() * y).transpose());
  check_size(static_cast<double>(x.rows()) * static_cast<double>(y.cols()), "the result of \"@\"");
  return Value::matrix(x * y);
}

bool truthy(const Value& v) {
  switch (v.kind()) {
    case Value::Kind::kNone: return false;
    case Value::Kind::kBool: return v.as_bool();
    case Value::Kind::kNumber: return v.as_number() != 0.0;
    case Value::Kind::kString: return !v.as_string().empty();
    case Value::Kind::kList: return !v.as_list().empty();
    case Value::Kind::kDict: return !v.as_dict().empty();
    case Value::Kind::kArray:
      if (v.size() == 1) return v.array()(0, 0) != 0.0;
      bad("a single truth value", v.describe(), "use np.all(...) or np.any(...) for arrays");
    case Value::Kind::kObject: case Value::Kind::kFunction: return true;
  }
  return true;
}

Value compare(int cmpop, const Value& a, const Value& b) {
  const CmpOp op = static_cast<CmpOp>(cmpop);
  auto num = [op](double x, double y) {
    switch (op) {
      case CmpOp::kLt: return x < y;
      case CmpOp::kLe: return x <= y;
      case CmpOp::kGt: return x > y;
      case CmpOp::kGe: return x >= y;
      case CmpOp::kEq: return x == y;
      case CmpOp::kNe: return x != y;
    }
    return false;
  };
  if (a.is_scalar() && b.is_scalar()) return Value::boolean(num(a.as_number(), b.as_number()));
  if (a.is_array() || b.is_array())
    return broadcast(a, b, std::string("\"") + to_text(op) + "\"",
                     [num](double x, double y) { return num(x, y) ? 1.0 : 0.0; });
  if (a.is_string() && b.is_string()) {
    const int c = a.as_string().compare(b.as_string());
    return Value::boolean(num(static_cast<double>(c), 0.0));
  }
  if (op == CmpOp::kEq || op == CmpOp::kNe) {
    bool eq = false;
    if (a.is_none() && b.is_none()) eq = true;
    else if (a.is_object() && b.is_object()) eq = a.as_object() == b.as_object() || a.as_object()->repr() == b.as_object()->repr();
    return Value::boolean(op == CmpOp::kEq ? eq : !eq);
  }
  bad(std::string("comparable values for \"") + to_text(op) + "\" (numbers with numbers, strings with strings)",
      a.describe() + " and " + b.describe());
}

}  // namespace mcv::lang

// ---- indexing ----
namespace mcv::lang {
namespace {

long long integral(double x, const std::string& what) {
  if (x != std::floor(x) || std::fabs(x) > 1e15) bad("an integer " + what, format_number(x));
  return static_cast<long long>(x);
}

Index position(double x, Index n, const std::string& axis) {
  const long long i0 = integral(x, "index");
  long long i = i0 < 0 ? i0 + n : i0;
  if (i < 0 || i >= n)
    bad("an index in [-" + std::to_string(n) + ", " + std::to_string(n) + ") for " + axis + " of size " +
            std::to_string(n),
        "index " + std::to_string(i0));
  return static_cast<Index>(i);
}

std::vector<Index> positions(const IndexItem& it, Index n, const std::string& axis) {
  if (!it.is_slice) return {position(it.index, n, axis)};
  const long long step = it.step ? integral(*it.step, "slice step") : 1;
  if (step == 0) bad("a non-zero slice step", "0");
  auto clamp = [&](double v, long long lo, long long hi) {
    long long x = integral(v, "slice bound");
    if (x < 0) x += n;
    return std::max(lo, std::min(hi, x));
  };
  long long start, stop;
  if (step > 0) {
    start = it.lo ? clamp(*it.lo, 0, n) : 0;
    stop = it.hi ? clamp(*it.hi, 0, n) : n;
  } else {
    start = it.lo ? clamp(*it.lo, -1, n - 1) : n - 1;
    stop = it.hi ? clamp(*it.hi, -1, n - 1) : -1;
  }
  std::vector<Index> out;
  for (long long i = start; step > 0 ? i < stop : i > stop; i += step) out.push_back(static_cast<Index>(i));
  return out;
}

std::string dict_keys(const Value::Dict& d) {
  std::string s;
  int n = 0;
  for (const auto& [k, unused] : d) {
    if (++n > 12) return s + ", ...";
    s += (s.empty() ? "\"" : ", \"") + k + "\"";
  }
  return s;
}

const Value& dict_key(const Value* key) {
  if (!key || !key->is_string())
    bad("a string key for the dict, e.g. d[\"name\"]", key ? key->describe() : "a slice");
  return *key;
}

// Rows and columns an array subscript selects; keep_r/keep_c tell which axes survive (slices).
struct Selection {
  std::vector<Index> rows, cols;
  bool keep_r = false, keep_c = false;
};

Selection select(const Value& a, const std::vector<IndexItem>& items) {
  const int nd = a.ndim();
  if (static_cast<int>(items.size()) > nd)
    bad("at most " + std::to_string(nd) + (nd == 1 ? " index" : " indices") + " for " + a.describe(),
        std::to_string(items.size()) + " indices");
  Selection s;
  const MatrixXd& m = a.array();
  s.rows = positions(items[0], m.rows(), nd == 1 ? "the vector" : "axis 0 (rows)");
  s.keep_r = items[0].is_slice;
  if (nd == 2) {
    if (items.size() == 2) {
      s.cols = positions(items[1], m.cols(), "axis 1 (columns)");
      s.keep_c = items[1].is_slice;
    } else {
      for (Index c = 0; c < m.cols(); ++c) s.cols.push_back(c);
      s.keep_c = true;
    }
  } else {
    s.cols = {0};
  }
  return s;
}

}  // namespace

Value index_read(const Value& v, const std::vector<IndexItem>& items, const Value* key) {
  switch (v.kind()) {
    case Value::Kind::kDict: {
      const std::string& k = dict_key(key).as_string();
      auto it = v.as_dict().find(k);
      if (it == v.as_dict().end()) {
        std::vector<std::string> names;
        for (const auto& [name, unused] : v.as_dict()) names.push_back(name);
        bad("a key of the dict (" + dict_keys(v.as_dict()) + ")", "\"" + k + "\"", did_you_mean(k, names));
      }
      return it->second;
    }
    case Value::Kind::kList: {
      if (key || items.size() != 1) bad("one integer index or slice for a list", key ? key->describe() : "several");
      const Value::List& l = v.as_list();
      const std::vector<Index> pos = positions(items[0], static_cast<Index>(l.size()), "the list");
      if (!items[0].is_slice) return l[pos[0]];
      Value::List out;
      for (Index p : pos) out.push_back(l[p]);
      return Value::list(std::move(out));
    }
    case Value::Kind::kArray: {
      if (key) bad("integer indices or slices for an array", key->describe());
      const Selection s = select(v, items);
      const MatrixXd& m = v.array();
      if (v.ndim() == 1) {
        if (!s.keep_r) return Value::number(m(s.rows[0], 0));
        VectorXd out(static_cast<Index>(s.rows.size()));
        for (std::size_t i = 0; i < s.rows.size(); ++i) out(i) = m(s.rows[i], 0);
        return Value::vector(out);
      }
      MatrixXd out(static_cast<Index>(s.rows.size()), static_cast<Index>(s.cols.size()));
      for (std::size_t r = 0; r < s.rows.size(); ++r)
        for (std::size_t c = 0; c < s.cols.size(); ++c) out(r, c) = m(s.rows[r], s.cols[c]);
      if (!s.keep_r && !s.keep_c) return Value::number(out(0, 0));
      if (!s.keep_r) return Value::vector(out.row(0).transpose());
      if (!s.keep_c) return Value::vector(out.col(0));
      return Value::matrix(out);
    }
    default: break;
  }
  bad("a list, array or dict to index", v.describe());
}

void index_write(Value& v, const std::vector<IndexItem>& items, const Value* key, const Value& rhs) {
  switch (v.kind()) {
    case Value::Kind::kDict: {
      const std::string& k = dict_key(key).as_string();
      if (v.read_only())
        bad("a writable dict", "a read-only measurement dict", "build a new dict for your results instead");
      v.mutable_dict()[k] = rhs;
      return;
    }
    case Value::Kind::kList: {
      if (key || items.size() != 1 || items[0].is_slice)
        bad("one integer index for a list element", key ? key->describe() : "a slice or several indices");
      const Index p = positions(items[0], static_cast<Index>(v.as_list().size()), "the list")[0];
      v.mutable_list()[p] = rhs;
      return;
    }
    case Value::Kind::kArray: {
      if (key) bad("integer indices or slices for an array", key->describe());
      const Selection s = select(v, items);
      const Index nr = static_cast<Index>(s.rows.size()), nc = static_cast<Index>(s.cols.size());
      const bool keep_r = s.keep_r, keep_c = v.ndim() == 2 && s.keep_c;
      std::string shape = !keep_r && !keep_c ? "a number"
                          : keep_r && keep_c ? "shape (" + std::to_string(nr) + ", " + std::to_string(nc) + ")"
                                             : "shape (" + std::to_string(keep_r ? nr : nc) + ",)";
      MatrixXd src(nr, nc);
      const Value r = as_array(rhs, "the assigned value");
      if (r.is_scalar()) {
        src.setConstant(r.as_number());
      } else if (!keep_r && !keep_c) {
        if (r.size() != 1) bad("a number for this element", r.describe());
        src(0, 0) = r.array()(0, 0);
      } else if (keep_r != keep_c) {  // 1-D selection of length L
        const Index len = keep_r ? nr : nc;
        const MatrixXd& a = r.array();
        const bool fits = (r.ndim() == 1 && a.rows() == len) ||
                          (r.ndim() == 2 && a.size() == len && (a.rows() == 1 || a.cols() == 1));
        if (!fits) bad("a value of " + shape + " (or a number) for this selection", r.describe());
        for (Index i = 0; i < len; ++i) {
          const double x = a.data()[i];
          if (keep_r) src(i, 0) = x;
          else src(0, i) = x;
        }
      } else {
        const MatrixXd& a = r.array();
        if (r.ndim() == 2 && a.rows() == nr && a.cols() == nc) {
          src = a;
        } else if (r.ndim() == 1 && a.rows() == nc) {
          src = a.col(0).transpose().replicate(nr, 1);
        } else {
          bad("a value of " + shape + " (or a number, or a row of length " + std::to_string(nc) +
                  ") for this selection",
              r.describe());
        }
      }
      MatrixXd& m = v.mutable_array();
      for (Index i = 0; i < nr; ++i)
        for (Index j = 0; j < nc; ++j) m(s.rows[i], s.cols[j]) = src(i, j);
      return;
    }
    default: break;
  }
  bad("a list, array or dict to assign into", v.describe());
}

}  // namespace mcv::lang
