#pragma once
// Certification of a compiled design and the gate (ARCHITECTURE.md "Proof obligations and the certificate").
//
// certify_design discharges every obligation the design's templates and the task bring (exec/obligation.h, the
// registry) on the very ControlSystem that executes, on the real Simbody plant, over the task's initial-state
// set (full plant state: arm and object joints, positions and rates; exec/task_spec.h initial_set).
//
// check_design_certificate is the gate's checker: it never trusts what the certificate's producer stored. It
// hashes the design and the task, compiles the design, rebuilds the closed loops, re-derives every
// deterministic obligation (interface shapes, Riccati solution and gain, model eigenvalues, the plant's
// equilibrium and one-period map spectrum) with its own tolerances and compares it with the stored evidence,
// requires every obligation the design and task bring to be present and certified, enforces the task's sample
// counts and confidence and the certificate seeds (samples drawn after the design was fixed, from streams no
// dialogue used), and re-simulates a subset of each sampled claim's samples that it chooses at check time.
// With a trusted key it also requires a valid signature by that key (verify/signature.h).

#include <Eigen/Dense>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "exec/obligation.h"
#include "exec/task_spec.h"
#include "synth/design_compiler.h"
#include "verify/certificate.h"
#include "verify/obligations.h"

namespace mcv::synth {

using exec::SampledTaskTrajectories;

struct CertifyOptions {
  int threads = 0;  // workers for sampled claims (0: hardware concurrency); never changes results
  // kDialogue: evaluations shown to a designer (seeds from dialogue_seed); kCertificate: the certificate's
  // fresh samples (seeds from the design's and the task's SHA-256, exec::certificate_seed).
  exec::SampleStream stream = exec::SampleStream::kCertificate;
  std::uint64_t dialogue_seed = 1;
  // kDialogue: fraction of the task's sample counts (at least exec::kMinDialogueSamples). The dialogue's samples
  // only guide the designer (counterexamples); the certificate draws the task's full counts afresh.
  double dialogue_sample_fraction = 0.1;
  // Called before each obligation is discharged with its name (progress lines); may be empty.
  std::function<void(const std::string&)> progress;
  // Wall-time budget of each obligation in seconds (0: none): past it the obligation is inconclusive with the
  // reason (exec::CertificationSettings::obligation_budget).
  double obligation_budget = 0.0;
};

struct CertificationOutcome {
  std::vector<verify::Obligation> obligations;
  exec::SampleStream stream = exec::SampleStream::kCertificate;
  Eigen::VectorXd x_eq;                  // plant equilibrium used (may be empty when none was found)
  Eigen::VectorXcd model_eigenvalues;    // eig(A - B K) of the task model (continuous), empty without one
  Eigen::VectorXcd plant_eigenvalues;    // eig(Phi) of the plant's one-period map at x_eq, empty when unavailable
  SampledTaskTrajectories sampled;       // from the task_convergence samples (at most 20)
  Json initial_set;                      // the initial-state set sampled claims drew from
  std::vector<exec::NotRequired> not_required;  // registered obligations this design need not discharge, and why
  bool too_slow = false;                 // a time budget ran out: the design is too slow to check
  verify::ObligationStatus status() const;  // combine() over the obligations (inconclusive when empty)
  // The refuted and inconclusive obligations with their counterexamples, in words, for the designer.
  std::string findings() const;
};

// What obligations see of a compiled design.
exec::DesignUnderTest design_under_test(const CompiledDesign& design, const CompileContext& context);

// Discharges the obligations of `design` for `task` (see above). Throws InputError only for inconsistent
// arguments; every problem of the design itself is an obligation outcome: a run-time failure of the design
// while the shared closed loops are built, or an enclosing time budget (core/interrupt.h) running out, leaves
// every obligation not yet discharged inconclusive with that reason.
CertificationOutcome certify_design(const CompiledDesign& design, const exec::TaskSpec& task,
                                    const CompileContext& context, const CertifyOptions& options = {});

// The certificate's "extra" member for an outcome: the task's name, the equilibrium, the initial-state set and how
// the samples were drawn (the stream, in words).
Json certificate_extra(const CertificationOutcome& outcome, const exec::TaskSpec& task);

// What certification does not check, in words, for the "What was not checked" section of reports.
std::vector<std::string> certification_limits();

struct GateOptions {
  std::optional<std::string> trusted_key;  // PEM public key file: a valid signature by it is required
  exec::AuditOptions audit;                // audit.seed: 0 draws one at check time (std::random_device)
  std::function<void(const std::string&)> progress;
};

struct GateReport {
  verify::CertificateCheck check;  // mismatches (the gate stays closed when any) and what was verified
  std::uint64_t audit_seed = 0;    // the audit seed used
  std::string signer;              // "unsigned", or the key id with the signature's status
  // The design as the checker compiled it: what the gate lets execute (empty when it did not get that far).
  std::optional<CompiledDesign> compiled;
  bool ok() const { return check.ok() && compiled.has_value(); }
  Json to_json() const;
};

// The gate's checker (see above). `where` names the certificate file in messages. Throws InputError for a
// malformed certificate or an unreadable key file; a design that does not compile is a mismatch.
GateReport check_design_certificate(const Json& certificate, const std::string& where, const std::string& design_text,
                                    const exec::TaskSpec& task, const std::string& task_text,
                                    const GateOptions& options = {});

}  // namespace mcv::synth
