#pragma once
// File and JSON helpers with errors that name the file and field.

#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <string>

namespace mcv {

using Json = nlohmann::json;

// Reads a whole file; throws InputError naming the path when it cannot be read.
std::string read_text_file(const std::string& path);

// Parses JSON text; throws InputError "<where>: line L, column C: malformed JSON: <parser message>" on malformed
// JSON and "<where>: line L, column C: field \"A[1][0]\": number 1e400 is out of the range of a double" on a
// number that overflows a double.
Json parse_json(const std::string& text, const std::string& where);
// read_text_file + parse_json (where = path).
Json read_json_file(const std::string& path);

// Canonical text of a JSON value: compact, object keys sorted (nlohmann's std::map order), invalid UTF-8 bytes
// replaced by U+FFFD so that hashing never throws. Equal values give equal text.
std::string canonical_json(const Json& j);

// Writes `text` to `path` atomically: a temporary file in the same folder, flushed, then renamed over `path`.
// An interrupted run never leaves a half-written file. Throws InputError when the folder is not writable.
void write_file_atomic(const std::string& path, const std::string& text);

// Creates the folder and its parents; throws InputError when it cannot.
void make_directories(const std::string& path);

// A matrix from a JSON list of rows, e.g. [[1, 2], [3, 4]]. `where` names the field in messages
// ("case.json: field \"A\""). Scalars and flat lists are rejected; every row must have the same length and every
// entry must be a finite number. An empty list gives a 0 x 0 matrix only when allow_empty.
Eigen::MatrixXd matrix_from_json(const Json& j, const std::string& where, bool allow_empty = false);

// A vector from a flat JSON list of finite numbers.
Eigen::VectorXd vector_from_json(const Json& j, const std::string& where);

// Matrix as a list of rows; vector as a flat list. Non-finite entries become null (JSON has no NaN).
Json matrix_to_json(const Eigen::MatrixXd& m);
Json vector_to_json(const Eigen::VectorXd& v);

// Complex eigenvalues as [[re, im], ...].
Json complex_to_json(const Eigen::VectorXcd& v);

}  // namespace mcv
