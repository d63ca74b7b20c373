#include "core/io.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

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

}  // namespace

Json read_json_file(const std::string& path) {
  const std::string text = read_text_file(path);
  try {
    return Json::parse(text);
  } catch (const Json::parse_error& e) {
    std::size_t line, col;
    line_col(text, e.byte == 0 ? 0 : e.byte - 1, &line, &col);
    std::string msg = e.what();
    // nlohmann's message starts with "[json.exception.parse_error.101] parse error at line ...: "; keep the tail.
    const auto pos = msg.find(": ");
    throw InputError(path + ": line " + std::to_string(line) + ", column " + std::to_string(col) +
                     ": malformed JSON: " + (pos == std::string::npos ? msg : msg.substr(pos + 2)));
  } catch (const Json::out_of_range& e) {
    // A number beyond the range of double (1e400; found by fuzz/fuzz_certificate). nlohmann names the literal
    // but not its position: locate its first occurrence.
    const std::string msg = e.what();
    const auto q0 = msg.find('\''), q1 = msg.rfind('\'');
    const std::string literal = q0 < q1 && q1 != std::string::npos ? msg.substr(q0 + 1, q1 - q0 - 1) : "";
    const std::size_t at = literal.empty() ? std::string::npos : text.find(literal);
    std::string where = path;
    if (at != std::string::npos) {
      std::size_t line, col;
      line_col(text, at, &line, &col);
      where += ": line " + std::to_string(line) + ", column " + std::to_string(col);
    }
    throw InputError(where + ": number out of range: " + literal + ", expected a finite number (|x| < 1.8e308)");
  }
}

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
