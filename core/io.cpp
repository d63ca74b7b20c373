#include "core/io.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include <unistd.h>

#include "core/error.h"

namespace mcv {

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open for reading (" + std::strerror(errno) + ")");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(path + ": read error");
  return ss.str();
}

namespace {

// Converts a byte offset into 1-based line and column.
void line_col(const std::string& text, std::size_t offset, std::size_t* line, std::size_t* col) {
  *line = 1;
  *col = 1;
  for (std::size_t i = 0; i < offset && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++*line;
      *col = 1;
    } else {
      ++*col;
    }
  }
}

// Tracks the field being parsed, for the one error nlohmann reports without a position (number overflow):
// a second pass over the text, on the error path only.
class FieldTracker : public nlohmann::json_sax<Json> {
 public:
  std::string field;              // e.g. "A[1][0]" where parsing stopped
  std::size_t position = 0;       // bytes read when it stopped
  std::string token;              // the offending token

  bool null() override { return value(); }
  bool boolean(bool) override { return value(); }
  bool number_integer(number_integer_t) override { return value(); }
  bool number_unsigned(number_unsigned_t) override { return value(); }
  bool number_float(number_float_t, const string_t&) override { return value(); }
  bool string(string_t&) override { return value(); }
  bool binary(binary_t&) override { return value(); }
  bool start_object(std::size_t) override { return push(true); }
  bool key(string_t& k) override {
    levels_.back().key = k;
    return true;
  }
  bool end_object() override { return pop(); }
  bool start_array(std::size_t) override { return push(false); }
  bool end_array() override { return pop(); }
  bool parse_error(std::size_t pos, const std::string& last_token, const nlohmann::detail::exception&) override {
    position = pos;
    token = last_token;
    for (const Level& l : levels_)
      field += l.object ? (field.empty() ? "" : ".") + l.key : "[" + std::to_string(l.index) + "]";
    return false;
  }

 private:
  struct Level {
    bool object;
    std::string key;
    std::size_t index = 0;
  };
  bool value() {
    if (!levels_.empty() && !levels_.back().object) ++levels_.back().index;
    return true;
  }
  bool push(bool object) {
    levels_.push_back(Level{object, "", 0});
    return true;
  }
  bool pop() {
    levels_.pop_back();
    return value();
  }
  std::vector<Level> levels_;
};

}  // namespace

Json parse_json(const std::string& text, const std::string& where) {
  try {
    return Json::parse(text);
  } catch (const Json::parse_error& e) {
    std::size_t line, col;
    line_col(text, e.byte == 0 ? 0 : e.byte - 1, &line, &col);
    std::string msg = e.what();
    // nlohmann's message starts with "[json.exception.parse_error.101] parse error at line ...: "; keep the tail.
    const auto pos = msg.find(": ");
    throw InputError(where + ": line " + std::to_string(line) + ", column " + std::to_string(col) +
                     ": malformed JSON: " + (pos == std::string::npos ? msg : msg.substr(pos + 2)));
  } catch (const Json::out_of_range&) {
    // A number beyond the range of a double (1e400): the only out_of_range the parser throws.
    FieldTracker tracker;
    Json::sax_parse(text, &tracker);
    std::size_t line, col;
    line_col(text, tracker.position >= tracker.token.size() ? tracker.position - tracker.token.size() : 0, &line,
             &col);
    throw InputError(where + ": line " + std::to_string(line) + ", column " + std::to_string(col) +
                     (tracker.field.empty() ? std::string() : ": field \"" + tracker.field + "\"") + ": number " +
                     tracker.token + " is out of the range of a double (magnitude at most 1.8e308)");
  }
}

Json read_json_file(const std::string& path) { return parse_json(read_text_file(path), path); }

void make_directories(const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec) throw InputError(path + ": cannot create folder (" + ec.message() + ")");
}

std::string canonical_json(const Json& j) { return j.dump(-1, ' ', false, Json::error_handler_t::replace); }

void write_file_atomic(const std::string& path, const std::string& text) {
  const std::filesystem::path target(path);
  const std::filesystem::path tmp =
      target.parent_path() / ("." + target.filename().string() + ".tmp" + std::to_string(::getpid()));
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(path + ": cannot open for writing (" + std::strerror(errno) + ")");
    out << text;
    out.flush();
    if (!out) {
      std::remove(tmp.c_str());
      throw InputError(path + ": write failed");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, target, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw InputError(path + ": cannot move the written file into place (" + ec.message() + ")");
  }
}

Eigen::MatrixXd matrix_from_json(const Json& j, const std::string& where, bool allow_empty) {
  if (!j.is_array()) throw InputError(where + ": expected a matrix as a list of rows, found " + j.type_name());
  if (j.empty()) {
    if (allow_empty) return Eigen::MatrixXd(0, 0);
    throw InputError(where + ": expected a non-empty matrix, found []");
  }
  const std::size_t rows = j.size();
  std::size_t cols = 0;
  for (std::size_t r = 0; r < rows; ++r) {
    if (!j[r].is_array())
      throw InputError(where + ": row " + std::to_string(r) + " is " + j[r].type_name() +
                       ", expected a list of numbers (write a 1 x 1 matrix as [[x]])");
    if (r == 0) cols = j[r].size();
    if (j[r].size() != cols)
      throw InputError(where + ": row " + std::to_string(r) + " has " + std::to_string(j[r].size()) +
                       " entries, row 0 has " + std::to_string(cols));
  }
  if (cols == 0) throw InputError(where + ": rows are empty");
  Eigen::MatrixXd m(rows, cols);
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t c = 0; c < cols; ++c) {
      const Json& v = j[r][c];
      if (!v.is_number())
        throw InputError(where + ": entry [" + std::to_string(r) + "][" + std::to_string(c) + "] is " +
                         v.type_name() + ", expected a finite number");
      const double x = v.get<double>();
      if (!std::isfinite(x))
        throw InputError(where + ": entry [" + std::to_string(r) + "][" + std::to_string(c) + "] is not finite");
      m(r, c) = x;
    }
  }
  return m;
}

Eigen::VectorXd vector_from_json(const Json& j, const std::string& where) {
  if (!j.is_array()) throw InputError(where + ": expected a list of numbers, found " + j.type_name());
  Eigen::VectorXd v(j.size());
  for (std::size_t i = 0; i < j.size(); ++i) {
    if (!j[i].is_number())
      throw InputError(where + ": entry " + std::to_string(i) + " is " + j[i].type_name() +
                       ", expected a finite number");
    v(i) = j[i].get<double>();
    if (!std::isfinite(v(i))) throw InputError(where + ": entry " + std::to_string(i) + " is not finite");
  }
  return v;
}

namespace {
Json number_or_null(double x) { return std::isfinite(x) ? Json(x) : Json(nullptr); }
}  // namespace

Json matrix_to_json(const Eigen::MatrixXd& m) {
  Json out = Json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    Json row = Json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(number_or_null(m(r, c)));
    out.push_back(std::move(row));
  }
  return out;
}

Json vector_to_json(const Eigen::VectorXd& v) {
  Json out = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(number_or_null(v(i)));
  return out;
}

Json complex_to_json(const Eigen::VectorXcd& v) {
  Json out = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i)
    out.push_back(Json::array({number_or_null(v(i).real()), number_or_null(v(i).imag())}));
  return out;
}

}  // namespace mcv
