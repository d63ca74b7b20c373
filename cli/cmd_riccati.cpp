// `mcverify riccati`: solve one CARE or DARE from a JSON case file and report the solution and its checks.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "cli/command.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/io.h"
#include "core/suggest.h"
#include "verify/riccati.h"

namespace {

using mcv::Json;
using mcv::verify::RiccatiKind;
using mcv::verify::RiccatiResult;

const char* const kHelp = R"(Input (JSON object; matrices as lists of rows, e.g. [[0, 1], [0, 0]]):
  "kind": "care" | "dare"
  "A": n x n,  "B": n x m,  "Q": n x n symmetric,  "R": m x m symmetric (positive definite for "care"),
  "S": n x m cross term (optional; omit, null or [] for none),  "description": free text (optional, ignored)
  CARE: A'X + XA - (XB + S) R^-1 (B'X + S') + Q = 0,            K = R^-1 (B'X + S')
  DARE: A'XA - X - (A'XB + S)(R + B'XB)^-1 (B'XA + S') + Q = 0,  K = (R + B'XB)^-1 (B'XA + S')
  (u = -K x; X is the stabilizing solution.)
Output (JSON, to stdout or --output):
  "status": "solved" | "no_stabilizing_solution" | "numerical_failure", "message",
  "X", "K", "residual_abs" (Frobenius norm), "residual_rel" (over the sum of the term norms),
  "closed_loop_eigenvalues": [[re, im], ...] of A - BK, "rcond" (of the subspace basis U1),
  "newton_steps", "seconds" (median wall time of one solve over --repeat solves, measured in-process).
Exit codes: 0 solved; 2 bad input (file, field, shape, symmetry, definiteness); 3 no stabilizing solution or
            numerical failure (the JSON report is still written); 130 interrupted by SIGINT or SIGTERM
            (between solves and refinement steps; nothing is written).)";

struct Options {
  std::string input, output;
  int repeat = 1;
  bool json = false;
};

const std::vector<std::string> kFields = {"description", "kind", "A", "B", "Q", "R", "S"};

// Rewrites a solver argument error "R: ..." as `case.json: field "R": ...`.
[[noreturn]] void rethrow_with_field(const std::string& path, const mcv::InputError& e) {
  const std::string msg = e.what();
  for (const char* f : {"A", "B", "Q", "R", "S"}) {
    const std::string prefix = std::string(f) + ": ";
    if (msg.rfind(prefix, 0) == 0)
      throw mcv::InputError(path + ": field \"" + f + "\": " + msg.substr(prefix.size()));
  }
  throw mcv::InputError(path + ": " + msg);
}

int run(const Options& opt) {
  const Json j = mcv::read_json_file(opt.input);
  const std::string& path = opt.input;
  if (!j.is_object()) throw mcv::InputError(path + ": expected a JSON object, found " + j.type_name());
  for (const auto& item : j.items()) {
    if (std::find(kFields.begin(), kFields.end(), item.key()) != kFields.end()) continue;
    const std::string hint = mcv::did_you_mean(item.key(), kFields);
    throw mcv::InputError(path + ": unknown field \"" + item.key() + "\"" + (hint.empty() ? "" : "; " + hint) +
                          " (expected " + mcv::join_names(kFields) + ")");
  }
  if (!j.contains("kind")) throw mcv::InputError(path + ": missing field \"kind\" (\"care\" or \"dare\")");
  const Json& jk = j.at("kind");
  if (!jk.is_string() || (jk != "care" && jk != "dare"))
    throw mcv::InputError(path + ": field \"kind\": expected \"care\" or \"dare\", found " + jk.dump());
  const RiccatiKind kind = jk == "care" ? RiccatiKind::kContinuous : RiccatiKind::kDiscrete;
  auto matrix = [&](const char* name) {
    if (!j.contains(name)) throw mcv::InputError(path + ": missing field \"" + std::string(name) + "\"");
    return mcv::matrix_from_json(j.at(name), path + ": field \"" + name + "\"");
  };
  const Eigen::MatrixXd A = matrix("A"), B = matrix("B"), Q = matrix("Q"), R = matrix("R");
  Eigen::MatrixXd S;
  if (j.contains("S") && !j.at("S").is_null()) S = mcv::matrix_from_json(j.at("S"), path + ": field \"S\"", true);

  RiccatiResult result;
  std::vector<double> seconds;
  seconds.reserve(opt.repeat);
  try {
    for (int i = 0; i < opt.repeat; ++i) {
      mcv::check_interrupted("solve " + std::to_string(i + 1) + " of " + std::to_string(opt.repeat));
      const auto t0 = std::chrono::steady_clock::now();
      result = kind == RiccatiKind::kContinuous ? mcv::verify::solve_care(A, B, Q, R, S)
                                                : mcv::verify::solve_dare(A, B, Q, R, S);
      const auto t1 = std::chrono::steady_clock::now();
      seconds.push_back(std::chrono::duration<double>(t1 - t0).count());
    }
  } catch (const mcv::InputError& e) {
    rethrow_with_field(path, e);
  }
  std::sort(seconds.begin(), seconds.end());
  const std::size_t h = seconds.size() / 2;
  const double median = seconds.size() % 2 ? seconds[h] : 0.5 * (seconds[h - 1] + seconds[h]);

  Json out;
  out["kind"] = jk;
  out["status"] = mcv::verify::to_string(result.status);
  out["message"] = result.message;
  out["X"] = mcv::matrix_to_json(result.X);
  out["K"] = mcv::matrix_to_json(result.K);
  auto number = [](double x) { return std::isfinite(x) ? Json(x) : Json(nullptr); };
  out["residual_abs"] = number(result.residual_abs);
  out["residual_rel"] = number(result.residual_rel);
  out["closed_loop_eigenvalues"] = mcv::complex_to_json(result.closed_loop_eigenvalues);
  out["rcond"] = number(result.rcond);
  out["newton_steps"] = result.newton_steps;
  out["repeat"] = opt.repeat;
  out["seconds"] = median;
  mcv::cli::emit_json(out, opt.output);
  return static_cast<int>(result.status == mcv::verify::RiccatiStatus::kSolved ? mcv::ExitCode::kSuccess
                                                                                 : mcv::ExitCode::kNumerical);
}

mcv::cli::RunFn setup(CLI::App& sub) {
  auto opt = std::make_shared<Options>();
  sub.add_option("--input", opt->input, "case file (JSON, format below)")->required();
  sub.add_option("--output", opt->output, "write the result JSON here (atomically) instead of stdout");
  sub.add_option("--repeat", opt->repeat, "solve this many times and report the median time (default 1)")
      ->check(CLI::Range(1, 1000000));
  sub.add_flag("--json", opt->json, "machine output (the output is always JSON; accepted for uniformity)");
  sub.footer(kHelp);
  return [opt] { return run(*opt); };
}

MCV_REGISTER_COMMAND("riccati", "solve a continuous (CARE) or discrete (DARE) algebraic Riccati equation", setup);

}  // namespace
