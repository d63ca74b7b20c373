#include "verify/certificate.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <ctime>
#include <limits>

#include "core/error.h"
#include "core/hash.h"
#include "core/version.h"
#include "verify/linear_systems.h"

namespace mcv::verify {

std::string canonical_text(const std::string& text) {
  std::string unified;
  unified.reserve(text.size() + 1);
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '\r') {
      unified += '\n';
      if (i + 1 < text.size() && text[i + 1] == '\n') ++i;
    } else {
      unified += text[i];
    }
  }
  std::string out;
  std::size_t start = 0;
  while (start <= unified.size()) {
    std::size_t end = unified.find('\n', start);
    if (end == std::string::npos) end = unified.size();
    std::size_t last = end;
    while (last > start && (unified[last - 1] == ' ' || unified[last - 1] == '\t')) --last;
    out.append(unified, start, last - start);
    out += '\n';
    start = end + 1;
  }
  while (!out.empty() && out.back() == '\n') out.pop_back();
  if (!out.empty()) out += '\n';
  return out;
}

std::string canonical_sha256(const std::string& text) { return sha256_hex(canonical_text(text)); }

ObligationStatus Certificate::status() const {
  if (obligations.empty()) return ObligationStatus::kInconclusive;
  ObligationStatus s = ObligationStatus::kCertified;
  for (const Obligation& o : obligations) s = combine(s, o.status);
  return s;
}

Json Certificate::to_json() const {
  Json obs = Json::array();
  for (const Obligation& o : obligations) obs.push_back(o.to_json());
  return Json{{"format", "mcverify-certificate"},
              {"version", version},
              {"design_sha256", design_sha256},
              {"task_sha256", task_sha256},
              {"designer", designer},
              {"created", created},
              {"status", verify::to_string(status())},
              {"obligations", obs},
              {"extra", extra}};
}

Certificate make_certificate(const std::string& design_text, const std::string& task_text, const std::string& designer,
                             std::vector<Obligation> obligations, Json extra) {
  Certificate c;
  c.version = kVersion;
  c.design_sha256 = canonical_sha256(design_text);
  c.task_sha256 = canonical_sha256(task_text);
  c.designer = designer;
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  c.created = buf;
  c.obligations = std::move(obligations);
  c.extra = std::move(extra);
  return c;
}

std::string certificate_content_sha256(const Json& certificate) {
  Json c = certificate;
  if (c.is_object()) c.erase("created");  // any JSON value has a hash (fuzz_certificate: erase threw on a number)
  if (c.contains("obligations") && c["obligations"].is_array())
    for (Json& o : c["obligations"])
      if (o.is_object()) o.erase("seconds");
  return sha256_hex(canonical_json(c));
}

void write_certificate(const std::string& path, const Certificate& certificate) {
  write_file_atomic(path, certificate.to_json().dump(2) + "\n");
}

Json CertificateCheck::to_json() const { return Json{{"ok", ok()}, {"mismatches", mismatches}, {"verified", verified}}; }

namespace {

std::string g(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

const Json& field(const Json& obj, const std::string& key, const std::string& where) {
  if (!obj.is_object()) throw InputError(where + ": expected an object, found " + obj.type_name());
  auto it = obj.find(key);
  if (it == obj.end()) throw InputError(where + ": missing field \"" + key + "\"");
  return *it;
}

std::string string_field(const Json& obj, const std::string& key, const std::string& where) {
  const Json& v = field(obj, key, where);
  if (!v.is_string()) throw InputError(where + ": field \"" + key + "\" must be a string, found " + v.type_name());
  return v.get<std::string>();
}

double number_field(const Json& obj, const std::string& key, const std::string& where) {
  const Json& v = field(obj, key, where);
  if (!v.is_number()) throw InputError(where + ": field \"" + key + "\" must be a number, found " + v.type_name());
  return v.get<double>();
}

Eigen::MatrixXd matrix_field(const Json& obj, const std::string& key, const std::string& where) {
  return matrix_from_json(field(obj, key, where), where + "." + key);
}

Eigen::VectorXcd complex_field(const Json& obj, const std::string& key, const std::string& where) {
  const Json& v = field(obj, key, where);
  const std::string w = where + "." + key;
  if (!v.is_array()) throw InputError(w + ": expected a list of [re, im] pairs");
  Eigen::VectorXcd z(static_cast<Eigen::Index>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) {
    const Json& p = v[i];
    if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number())
      throw InputError(w + "[" + std::to_string(i) + "]: expected [re, im] with finite numbers");
    z[static_cast<Eigen::Index>(i)] = {p[0].get<double>(), p[1].get<double>()};
  }
  return z;
}

// Largest relative distance after greedy nearest matching of two eigenvalue lists; inf when sizes differ.
double eigen_mismatch(const Eigen::VectorXcd& stored, const Eigen::VectorXcd& recomputed) {
  if (stored.size() != recomputed.size()) return std::numeric_limits<double>::infinity();
  std::vector<bool> used(static_cast<std::size_t>(recomputed.size()), false);
  double worst = 0.0;
  for (Eigen::Index i = 0; i < stored.size(); ++i) {
    Eigen::Index best = -1;
    double bd = std::numeric_limits<double>::infinity();
    for (Eigen::Index j = 0; j < recomputed.size(); ++j) {
      if (used[static_cast<std::size_t>(j)]) continue;
      const double d = std::abs(stored[i] - recomputed[j]);
      if (d < bd) {
        bd = d;
        best = j;
      }
    }
    used[static_cast<std::size_t>(best)] = true;
    worst = std::max(worst, bd / std::max(1.0, std::abs(recomputed[best])));
  }
  return worst;
}

struct Checker {
  CertificateCheck& out;
  const CertificateCheckTolerances& tol;

  void mismatch(const std::string& s) { out.mismatches.push_back(s); }
  void verified(const std::string& s) { out.verified.push_back(s); }

  void eigen_compare(const std::string& who, const std::string& what, const Eigen::VectorXcd& stored,
                     const Eigen::MatrixXd& M) {
    const Eigen::VectorXcd re = eigenvalues(M);
    const double d = eigen_mismatch(stored, re);
    if (!(d <= tol.eigenvalue_rel))
      mismatch(who + ": stored " + what + " differ from those recomputed from the stored matrices (relative distance " +
               g(d) + ")");
    else
      verified(who + ": " + what + " recomputed");
  }

  void riccati(const std::string& who, ObligationStatus status, const Json& ev, const Json& settings,
               const std::string& w) {
    if (!ev.contains("X")) {
      if (status == ObligationStatus::kCertified) mismatch(who + ": certified but the evidence has no solution X");
      return;
    }
    const std::string kind_s = string_field(ev, "kind", w);
    if (kind_s != "continuous" && kind_s != "discrete")
      throw InputError(w + ".kind: expected \"continuous\" or \"discrete\", found \"" + kind_s + "\"");
    const RiccatiKind kind = kind_s == "continuous" ? RiccatiKind::kContinuous : RiccatiKind::kDiscrete;
    const Eigen::MatrixXd A = matrix_field(ev, "A", w), B = matrix_field(ev, "B", w), Q = matrix_field(ev, "Q", w),
                          R = matrix_field(ev, "R", w), S = matrix_field(ev, "S", w), X = matrix_field(ev, "X", w),
                          K = matrix_field(ev, "K", w);
    const Eigen::Index n = A.rows(), m = B.cols();
    if (A.cols() != n || B.rows() != n || Q.rows() != n || Q.cols() != n || R.rows() != m || R.cols() != m ||
        S.rows() != n || S.cols() != m || X.rows() != n || X.cols() != n || K.rows() != m || K.cols() != n)
      throw InputError(w + ": matrices A, B, Q, R, S, X, K have inconsistent shapes");
    const double stored = number_field(ev, "residual_rel", w);
    const RiccatiResidual res = riccati_residual(kind, A, B, Q, R, S, X);
    const bool agree = (res.rel <= std::max(tol.residual_factor * stored, tol.residual_floor)) &&
                       (stored <= std::max(tol.residual_factor * res.rel, tol.residual_floor));
    if (!agree) mismatch(who + ": stored residual_rel " + g(stored) + " but recomputed " + g(res.rel));
    else verified(who + ": residual recomputed (" + g(res.rel) + ")");
    if (status == ObligationStatus::kCertified && settings.contains("residual_tol")) {
      const double rt = number_field(settings, "residual_tol", w + ".settings");
      if (!(res.rel <= rt)) mismatch(who + ": certified but the recomputed residual " + g(res.rel) + " exceeds residual_tol " + g(rt));
    }
    try {
      const Eigen::MatrixXd K2 = riccati_gain(kind, A, B, R, S, X);
      const double dk = (K - K2).norm() / std::max(1.0, K2.norm());
      if (!(dk <= tol.gain_rel)) mismatch(who + ": stored K differs from the gain recomputed from X (relative " + g(dk) + ")");
      else verified(who + ": gain K recomputed from X");
    } catch (const NumericalError& e) {
      mismatch(who + ": gain cannot be recomputed: " + e.what());
    }
    const double asym = (X - X.transpose()).norm();
    if (status == ObligationStatus::kCertified && !(asym <= tol.symmetry_tol * std::max(1.0, X.norm())))
      mismatch(who + ": certified but X is not symmetric (||X - X'|| = " + g(asym) + ")");
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (X + X.transpose()), Eigen::EigenvaluesOnly);
    const double lmin = es.eigenvalues().minCoeff(), lmax = es.eigenvalues().cwiseAbs().maxCoeff();
    if (status == ObligationStatus::kCertified && !(lmin >= -tol.psd_tol * std::max(1.0, lmax)))
      mismatch(who + ": certified but X is not positive semidefinite (smallest eigenvalue " + g(lmin) + ")");
    const Eigen::MatrixXd Acl = A - B * K;
    eigen_compare(who, "closed-loop eigenvalues", complex_field(ev, "closed_loop_eigenvalues", w), Acl);
    const StabilityMargin sm =
        stability_margin(Acl, kind == RiccatiKind::kContinuous ? TimeDomain::kContinuous : TimeDomain::kDiscrete);
    if (status == ObligationStatus::kCertified && !sm.stable)
      mismatch(who + ": certified but A - BK is unstable (recomputed " +
               (kind == RiccatiKind::kContinuous ? "spectral abscissa " : "spectral radius ") + g(sm.value) + ")");
  }

  void model_stability(const std::string& who, ObligationStatus status, const Json& ev, const Json& settings,
                       const std::string& w) {
    const std::string kind_s = string_field(ev, "kind", w);
    const TimeDomain d = kind_s == "discrete" ? TimeDomain::kDiscrete : TimeDomain::kContinuous;
    const Eigen::MatrixXd A = matrix_field(ev, "A", w), B = matrix_field(ev, "B", w), K = matrix_field(ev, "K", w);
    if (A.cols() != A.rows() || B.rows() != A.rows() || K.rows() != B.cols() || K.cols() != A.rows())
      throw InputError(w + ": matrices A, B, K have inconsistent shapes");
    const Eigen::MatrixXd Acl = A - B * K;
    eigen_compare(who, "eigenvalues", complex_field(ev, "eigenvalues", w), Acl);
    const double margin = settings.contains("margin") ? number_field(settings, "margin", w + ".settings") : 0.0;
    const StabilityMargin sm = stability_margin(Acl, d, margin);
    if ((status == ObligationStatus::kCertified) != sm.stable && status != ObligationStatus::kInconclusive)
      mismatch(who + ": status " + to_string(status) + " but the recomputed stability margin is " + g(sm.margin) +
               " (required " + g(margin) + ")");
  }

  void plant_stability(const std::string& who, ObligationStatus status, const Json& ev, const Json& settings,
                       const std::string& w) {
    bool unstable = false;
    if (ev.contains("A") && ev.contains("continuous")) {
      const Eigen::MatrixXd A = matrix_field(ev, "A", w);
      eigen_compare(who, "continuous eigenvalues", complex_field(field(ev, "continuous", w), "eigenvalues", w + ".continuous"), A);
      unstable |= !stability_margin(A, TimeDomain::kContinuous).stable;
    }
    if (ev.contains("A_c") && ev.contains("B_c") && ev.contains("K_x") && ev.contains("continuous")) {
      const Eigen::MatrixXd Acl = matrix_field(ev, "A_c", w) + matrix_field(ev, "B_c", w) * matrix_field(ev, "K_x", w);
      eigen_compare(who, "continuous eigenvalues", complex_field(field(ev, "continuous", w), "eigenvalues", w + ".continuous"), Acl);
      unstable |= !stability_margin(Acl, TimeDomain::kContinuous).stable;
    }
    if (ev.contains("Phi") && ev.contains("sampled_data")) {
      const Eigen::MatrixXd Phi = matrix_field(ev, "Phi", w);
      eigen_compare(who, "sampled-data eigenvalues",
                    complex_field(field(ev, "sampled_data", w), "eigenvalues", w + ".sampled_data"), Phi);
      unstable |= !stability_margin(Phi, TimeDomain::kDiscrete).stable;
    }
    if (status == ObligationStatus::kCertified && ev.contains("neutral_modes")) {
      semistability(who, ev, settings, w);
      return;
    }
    if (status == ObligationStatus::kCertified && unstable)
      mismatch(who + ": certified but a stored linearization is unstable");
  }

  // A semistability claim (verify/semistability.h): the stored Phi must have exactly as many eigenvalues within
  // neutral_tol of 1 as neutral modes are listed, the rest must lie inside the unit circle with the stored
  // transversal radius; the same for A_c + B_c K_x (the d eigenvalues nearest 0 set aside). The tangency of the
  // neutral modes needs the plant and is not re-checked here.
  void semistability(const std::string& who, const Json& ev, const Json& settings, const std::string& w) {
    const Json& modes = field(ev, "neutral_modes", w);
    if (!modes.is_array()) throw InputError(w + ".neutral_modes: expected a list");
    const std::size_t d = modes.size();
    const double neutral_tol = number_field(settings, "neutral_tol", w + ".settings");
    const Eigen::MatrixXd Phi = matrix_field(ev, "Phi", w);
    const Eigen::VectorXcd lambda = eigenvalues(Phi);
    std::size_t neutral = 0;
    double rho = 0.0;
    for (Eigen::Index i = 0; i < lambda.size(); ++i) {
      if (std::abs(lambda[i] - 1.0) <= neutral_tol)
        ++neutral;
      else
        rho = std::max(rho, std::abs(lambda[i]));
    }
    const double rho_stored = number_field(ev, "transversal_spectral_radius", w);
    if (neutral != d)
      mismatch(who + ": " + std::to_string(d) + " neutral modes stored but Phi has " + std::to_string(neutral) +
               " eigenvalues within " + g(neutral_tol) + " of 1");
    if (!(rho < 1.0))
      mismatch(who + ": certified semistable but the recomputed transversal spectral radius is " + g(rho));
    if (!(std::abs(rho - rho_stored) <= tol.eigenvalue_rel * std::max(1.0, rho)))
      mismatch(who + ": stored transversal spectral radius " + g(rho_stored) + " differs from the recomputed " + g(rho));
    if (ev.contains("A_c") && ev.contains("B_c") && ev.contains("K_x") && ev.contains("transversal_spectral_abscissa")) {
      const Eigen::MatrixXd Acl = matrix_field(ev, "A_c", w) + matrix_field(ev, "B_c", w) * matrix_field(ev, "K_x", w);
      Eigen::VectorXcd mu = eigenvalues(Acl);
      std::vector<std::complex<double>> sorted(mu.data(), mu.data() + mu.size());
      std::sort(sorted.begin(), sorted.end(),
                [](const std::complex<double>& a, const std::complex<double>& b) { return std::abs(a) < std::abs(b); });
      double alpha = -INFINITY;
      for (std::size_t i = d; i < sorted.size(); ++i) alpha = std::max(alpha, sorted[i].real());
      const double alpha_stored = number_field(ev, "transversal_spectral_abscissa", w);
      if (!(alpha < 0.0))
        mismatch(who + ": certified semistable but the recomputed transversal spectral abscissa is " + g(alpha));
      if (!(std::abs(alpha - alpha_stored) <= tol.eigenvalue_rel * std::max(1.0, std::abs(alpha))))
        mismatch(who + ": stored transversal spectral abscissa " + g(alpha_stored) + " differs from the recomputed " +
                 g(alpha));
    }
    verified(who + ": semistability: neutral eigenvalues and transversal spectrum recomputed (tangency of the "
                   "neutral modes to the equilibria not re-checked: it needs the plant)");
  }

  void statistics(const std::string& who, ObligationStatus status, const Json& st, const std::string& w) {
    const double N = number_field(st, "samples", w), passed = number_field(st, "passed", w);
    const double beta = number_field(st, "beta", w);
    if (status != ObligationStatus::kCertified) return;
    if (passed != N) mismatch(who + ": certified but only " + g(passed) + " of " + g(N) + " samples passed");
    if (!(N > 0 && beta > 0 && beta < 1)) {
      mismatch(who + ": certified with invalid sample statistics (N " + g(N) + ", beta " + g(beta) + ")");
      return;
    }
    const double eps = std::log(1.0 / beta) / N;
    const Json& e = field(st, "epsilon", w);
    if (!e.is_number() || std::abs(e.get<double>() - eps) > 1e-12 * std::max(1.0, eps))
      mismatch(who + ": stored epsilon does not equal ln(1/beta)/N = " + g(eps));
    else verified(who + ": sample bound recomputed");
  }
};

}  // namespace

std::vector<Obligation> certificate_obligations(const Json& cert, const std::string& where) {
  const Json& obs = field(cert, "obligations", where);
  if (!obs.is_array()) throw InputError(where + ": field \"obligations\" must be a list");
  std::vector<Obligation> out;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const std::string w = where + ": obligations[" + std::to_string(i) + "]";
    Obligation ob;
    ob.name = string_field(obs[i], "name", w);
    ob.status = obligation_status_from_string(string_field(obs[i], "status", w), w + ".status");
    if (obs[i].contains("message") && obs[i]["message"].is_string()) ob.message = obs[i]["message"].get<std::string>();
    ob.evidence = field(obs[i], "evidence", w);
    ob.settings = field(obs[i], "settings", w);
    if (!ob.evidence.is_object() || !ob.settings.is_object())
      throw InputError(w + ": evidence and settings must be objects");
    ob.seconds = number_field(obs[i], "seconds", w);
    out.push_back(std::move(ob));
  }
  return out;
}

CertificateCheck check_certificate(const Json& cert, const std::string& where,
                                   const std::optional<std::string>& design_text,
                                   const std::optional<std::string>& task_text,
                                   const CertificateCheckTolerances& tolerances) {
  CertificateCheck out;
  Checker ck{out, tolerances};
  if (!cert.is_object()) throw InputError(where + ": expected a JSON object, found " + cert.type_name());
  string_field(cert, "version", where);
  for (const char* key : {"design_sha256", "task_sha256"}) {
    const std::string h = string_field(cert, key, where);
    if (h.size() != 64 || h.find_first_not_of("0123456789abcdef") != std::string::npos)
      throw InputError(where + ": field \"" + key + "\" must be 64 lowercase hex digits");
  }
  if (design_text) {
    const std::string h = canonical_sha256(*design_text);
    if (h != cert["design_sha256"].get<std::string>())
      ck.mismatch("design_sha256: stored " + cert["design_sha256"].get<std::string>() + " but the design hashes to " + h);
    else ck.verified("design_sha256");
  }
  if (task_text) {
    const std::string h = canonical_sha256(*task_text);
    if (h != cert["task_sha256"].get<std::string>())
      ck.mismatch("task_sha256: stored " + cert["task_sha256"].get<std::string>() + " but the task hashes to " + h);
    else ck.verified("task_sha256");
  }
  const Json& obs = field(cert, "obligations", where);
  if (!obs.is_array()) throw InputError(where + ": field \"obligations\" must be a list");
  ObligationStatus overall = obs.empty() ? ObligationStatus::kInconclusive : ObligationStatus::kCertified;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const std::string w = where + ": obligations[" + std::to_string(i) + "]";
    const Json& o = obs[i];
    const std::string name = string_field(o, "name", w);
    const ObligationStatus st = obligation_status_from_string(string_field(o, "status", w), w + ".status");
    const Json& ev = field(o, "evidence", w);
    const Json& settings = field(o, "settings", w);
    number_field(o, "seconds", w);
    if (!ev.is_object()) throw InputError(w + ".evidence: expected an object");
    if (!settings.is_object()) throw InputError(w + ".settings: expected an object");
    overall = combine(overall, st);
    const std::string who = "obligation " + name;
    // An obligation that was not discharged (a time budget, a run-time failure of the design) claims nothing and
    // may carry no evidence; a certified one without evidence is a mismatch, never skipped.
    if (ev.empty()) {
      if (st == ObligationStatus::kCertified) ck.mismatch(who + ": certified but the evidence is empty");
      continue;
    }
    if (name == "riccati") ck.riccati(who, st, ev, settings, w + ".evidence");
    else if (name == "model_stability") ck.model_stability(who, st, ev, settings, w + ".evidence");
    else if (name == "plant_stability") ck.plant_stability(who, st, ev, settings, w + ".evidence");
    for (const char* key : {"statistics", "trajectory_statistics", "level_statistics"})
      if (ev.contains(key)) ck.statistics(who, st, ev[key], w + ".evidence." + key);
  }
  if (cert.contains("status")) {
    if (!cert["status"].is_string()) throw InputError(where + ": field \"status\" must be a string");
    const ObligationStatus stored = obligation_status_from_string(cert["status"].get<std::string>(), where + ": status");
    if (stored != overall)
      ck.mismatch(std::string("status: stored ") + to_string(stored) + " but the obligations give " + to_string(overall));
  }
  return out;
}

}  // namespace mcv::verify
