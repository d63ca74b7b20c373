#pragma once
// The certificate: versioned JSON evidence that a design's proof obligations were discharged, and its independent
// checker.
//
// Layout: {"format": "mcverify-certificate", "version": mcv::kVersion, "design_sha256", "task_sha256",
// "designer", "created" (ISO 8601 UTC), "status" (certified iff every obligation is), "obligations": [{"name",
// "status", "message", "counterexample"?, "evidence", "settings", "seconds"}], "extra": {...}}.
// Hashes are SHA-256 of the canonical text (canonical_text below), so line endings and trailing blanks do not
// change them.
//
// The checker re-verifies without trusting the producer: hashes (when the files are given), the overall status,
// and per obligation what can be recomputed from the stored evidence: riccati (residual recomputed with
// riccati_residual from A, B, Q, R, S, X; K recomputed from X; eig(A - BK); a certified status also implies
// residual below the stored tolerance, X symmetric PSD and a stable closed loop), model_stability and
// plant_stability (eigenvalues recomputed from the stored matrices; status consistent with the margin), and
// sampled claims (a certified claim has passed == samples and epsilon == ln(1/beta)/N).

#include <optional>
#include <string>
#include <vector>

#include "core/io.h"
#include "verify/obligations.h"

namespace mcv::verify {

// \r\n and \r become \n, trailing spaces and tabs are removed from every line, trailing empty lines are dropped,
// and the text ends with exactly one \n (the empty text stays empty).
std::string canonical_text(const std::string& text);
std::string canonical_sha256(const std::string& text);  // sha256_hex(canonical_text(text))

struct Certificate {
  std::string version;
  std::string design_sha256, task_sha256;
  std::string designer;
  std::string created;
  std::vector<Obligation> obligations;
  Json extra = Json::object();
  // combine() over the obligations; a certificate without obligations is inconclusive.
  ObligationStatus status() const;
  Json to_json() const;
};

// A certificate for the given texts (hashed canonically), stamped with mcv::kVersion and the current UTC time.
Certificate make_certificate(const std::string& design_text, const std::string& task_text, const std::string& designer,
                             std::vector<Obligation> obligations, Json extra = Json::object());

// SHA-256 of canonical_json of a certificate without its volatile fields ("created" and every obligation's
// "seconds"): equal for equal designs, tasks, settings and outcomes (replay determinism is checked on it).
std::string certificate_content_sha256(const Json& certificate);

// Writes to_json() atomically (core/io.h write_file_atomic).
void write_certificate(const std::string& path, const Certificate& certificate);

// The obligations of a certificate JSON (name, status, message, evidence, settings, seconds; counterexamples are
// not read back). Throws InputError naming the field for a malformed entry.
std::vector<Obligation> certificate_obligations(const Json& certificate, const std::string& where);

// Named tolerances of the checker.
struct CertificateCheckTolerances {
  double residual_factor = 10.0;   // stored and recomputed residuals must agree within this factor ...
  double residual_floor = 1e-12;   // ... unless both are below this floor
  double gain_rel = 1e-8;          // ||K_stored - K(X)||_F <= gain_rel * max(1, ||K(X)||_F)
  double eigenvalue_rel = 1e-8;    // |lambda_stored - lambda| <= eigenvalue_rel * max(1, |lambda|), matched pairwise
  double psd_tol = 1e-10;          // lambda_min(X) >= -psd_tol * max(1, ||X||_2)
  double symmetry_tol = 1e-10;     // ||X - X'||_F <= symmetry_tol * max(1, ||X||_F)
};

struct CertificateCheck {
  std::vector<std::string> mismatches;  // empty when the certificate checks
  std::vector<std::string> verified;    // what was recomputed and agreed
  bool ok() const { return mismatches.empty(); }
  Json to_json() const;                 // {"ok", "mismatches", "verified"}
};

// Checks a parsed certificate. `where` names the file in messages. design_text / task_text, when given, are
// hashed and compared. Throws InputError naming the field for a malformed certificate (missing keys, wrong
// types, unknown status, wrong matrix shapes).
CertificateCheck check_certificate(const Json& certificate, const std::string& where,
                                   const std::optional<std::string>& design_text = std::nullopt,
                                   const std::optional<std::string>& task_text = std::nullopt,
                                   const CertificateCheckTolerances& tolerances = {});

}  // namespace mcv::verify
