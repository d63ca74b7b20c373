#include "lang/value.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <algorithm>
#include <cctype>

namespace mcv::lang {

std::optional<Value> Object::attribute(const std::string&) const { return std::nullopt; }

std::string format_number(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  char buf[40];
  if (x == std::floor(x) && std::fabs(x) < 1e15) {
    std::snprintf(buf, sizeof buf, "%.0f", x);
    return std::string(buf) == "-0" ? "-0" : buf;
  }
  for (int digits = 6; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, x);
    if (std::strtod(buf, nullptr) == x) break;
  }
  return buf;
}

Value Value::boolean(bool b) {
  Value v;
  v.kind_ = Kind::kBool;
  v.flag_ = b;
  return v;
}
Value Value::number(double x) {
  Value v;
  v.kind_ = Kind::kNumber;
  v.number_ = x;
  return v;
}
Value Value::string(std::string s) {
  Value v;
  v.kind_ = Kind::kString;
  v.string_ = std::make_shared<const std::string>(std::move(s));
  return v;
}
Value Value::vector(const Eigen::VectorXd& x) {
  Value v;
  v.kind_ = Kind::kArray;
  v.ndim_ = 1;
  v.array_ = std::make_shared<Eigen::MatrixXd>(x);
  return v;
}
Value Value::matrix(const Eigen::MatrixXd& m) {
  Value v;
  v.kind_ = Kind::kArray;
  v.ndim_ = 2;
  v.array_ = std::make_shared<Eigen::MatrixXd>(m);
  return v;
}
Value Value::list(List items) {
  Value v;
  v.kind_ = Kind::kList;
  for (const auto& x : items) v.nesting_ = std::max(v.nesting_, x.nesting_);
  v.nesting_ += 1;
  v.list_ = std::make_shared<List>(std::move(items));
  return v;
}
Value Value::dict(Dict entries, bool read_only) {
  Value v;
  v.kind_ = Kind::kDict;
  v.read_only_ = read_only;
  for (const auto& [k, x] : entries) v.nesting_ = std::max(v.nesting_, x.nesting_);
  v.nesting_ += 1;
  v.dict_ = std::make_shared<Dict>(std::move(entries));
  return v;
}
Value Value::object(std::shared_ptr<const Object> o) {
  Value v;
  v.kind_ = Kind::kObject;
  v.object_ = std::move(o);
  return v;
}
Value Value::function(std::shared_ptr<const FunctionDef> f) {
  Value v;
  v.kind_ = Kind::kFunction;
  v.function_ = std::move(f);
  return v;
}
Value Value::native(std::shared_ptr<const NativeFunction> f) {
  Value v;
  v.kind_ = Kind::kFunction;
  v.native_ = std::move(f);
  return v;
}

Eigen::MatrixXd& Value::mutable_array() {
  if (array_.use_count() > 1) array_ = std::make_shared<Eigen::MatrixXd>(*array_);
  return *array_;
}
Value::List& Value::mutable_list() {
  if (list_.use_count() > 1) list_ = std::make_shared<List>(*list_);
  return *list_;
}
Value::Dict& Value::mutable_dict() {
  if (dict_.use_count() > 1) dict_ = std::make_shared<Dict>(*dict_);
  return *dict_;
}

std::string Value::shape_text() const {
  if (!is_array()) return "()";
  if (ndim_ == 1) return "(" + std::to_string(array_->rows()) + ",)";
  return "(" + std::to_string(array_->rows()) + ", " + std::to_string(array_->cols()) + ")";
}

std::string Value::describe() const {
  switch (kind_) {
    case Kind::kNone: return "None";
    case Kind::kBool: return flag_ ? "True" : "False";
    case Kind::kNumber: return "a number (" + format_number(number_) + ")";
    case Kind::kString: {
      const std::string s = string_->size() > 30 ? string_->substr(0, 30) + "..." : *string_;
      return "a string \"" + s + "\"";
    }
    case Kind::kArray:
      return ndim_ == 1 ? "a vector of shape " + shape_text() : "a matrix of shape " + shape_text();
    case Kind::kList: return "a list of " + std::to_string(list_->size()) + " items";
    case Kind::kDict: {
      std::string keys;
      int n = 0;
      for (const auto& [k, unused] : *dict_) {
        if (++n > 8) {
          keys += ", ...";
          break;
        }
        keys += (keys.empty() ? "\"" : ", \"") + k + "\"";
      }
      return dict_->empty() ? "an empty dict" : "a dict with keys " + keys;
    }
    case Kind::kObject: return "a " + object_->type_name() + " object";
    case Kind::kFunction: return "a function";
  }
  return "a value";
}

std::string Value::repr() const {
  switch (kind_) {
    case Kind::kNone: return "None";
    case Kind::kBool: return flag_ ? "True" : "False";
    case Kind::kNumber: return format_number(number_);
    case Kind::kString: return "\"" + *string_ + "\"";
    case Kind::kArray: {
      auto row = [&](Eigen::Index r) {
        std::string s = "[";
        for (Eigen::Index c = 0; c < array_->cols(); ++c) s += (c ? ", " : "") + format_number((*array_)(r, c));
        return s + "]";
      };
      if (ndim_ == 1) {
        std::string s = "array([";
        for (Eigen::Index i = 0; i < array_->rows(); ++i) s += (i ? ", " : "") + format_number((*array_)(i, 0));
        return s + "])";
      }
      std::string s = "array([";
      for (Eigen::Index r = 0; r < array_->rows(); ++r) s += (r ? ", " : "") + row(r);
      return s + "])";
    }
    case Kind::kList: {
      std::string s = "[";
      for (std::size_t i = 0; i < list_->size(); ++i) s += (i ? ", " : "") + (*list_)[i].repr();
      return s + "]";
    }
    case Kind::kDict: {
      std::string s = "{";
      bool first = true;
      for (const auto& [k, v] : *dict_) {
        s += (first ? "\"" : ", \"") + k + "\": " + v.repr();
        first = false;
      }
      return s + "}";
    }
    case Kind::kObject: return object_->repr();
    case Kind::kFunction: return "<function>";
  }
  return "?";
}

double Value::to_number(const std::string& what) const {
  if (is_scalar()) return as_number();
  if (is_array() && array_->size() == 1) return (*array_)(0, 0);
  throw ArgumentError{what + " as a number", describe(), ""};
}

Eigen::VectorXd Value::to_vector(const std::string& what) const {
  if (is_scalar()) return Eigen::VectorXd::Constant(1, as_number());
  if (is_array()) {
    if (ndim_ == 1) return *array_;
    if (array_->rows() == 1) return array_->row(0).transpose();
    if (array_->cols() == 1) return array_->col(0);
  }
  if (is_list()) {
    Eigen::VectorXd v(static_cast<Eigen::Index>(list_->size()));
    for (std::size_t i = 0; i < list_->size(); ++i) {
      if (!(*list_)[i].is_scalar())
        throw ArgumentError{what + " as a list of numbers", "item " + std::to_string(i) + " is " +
                                                               (*list_)[i].describe(), ""};
      v(static_cast<Eigen::Index>(i)) = (*list_)[i].as_number();
    }
    return v;
  }
  throw ArgumentError{what + " as a vector", describe(), ""};
}

Eigen::MatrixXd Value::to_matrix(const std::string& what) const {
  if (is_scalar()) return Eigen::MatrixXd::Constant(1, 1, as_number());
  if (is_array()) return ndim_ == 2 ? *array_ : Eigen::MatrixXd(array_->transpose());
  if (is_list()) {
    const List& rows = *list_;
    if (rows.empty()) return Eigen::MatrixXd(0, 0);
    const Eigen::VectorXd first = rows[0].to_vector(what + " row 0");
    Eigen::MatrixXd m(static_cast<Eigen::Index>(rows.size()), first.size());
    for (std::size_t r = 0; r < rows.size(); ++r) {
      const Eigen::VectorXd row = rows[r].to_vector(what + " row " + std::to_string(r));
      if (row.size() != first.size())
        throw ArgumentError{what + " with rows of equal length " + std::to_string(first.size()),
                            "row " + std::to_string(r) + " of length " + std::to_string(row.size()), ""};
      m.row(static_cast<Eigen::Index>(r)) = row.transpose();
    }
    return m;
  }
  throw ArgumentError{what + " as a matrix", describe(), ""};
}

const Value* CallArgs::keyword(const std::string& name) const {
  for (const auto& [k, v] : keywords)
    if (k == name) return &v;
  return nullptr;
}

const Value* CallArgs::get(std::size_t i, const std::string& name) const {
  if (i < positional.size()) return &positional[i];
  return keyword(name);
}

}  // namespace mcv::lang
