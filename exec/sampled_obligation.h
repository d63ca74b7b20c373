#pragma once
// Sampled claims over the task's initial-state set (exec/obligation.h): the common discharge and the checker's
// audit.
//
// Discharge: N states x_i, column i from sample_stream(seed, i) of the initial-state set (uniform on the box of
// plant states the task declares: arm and object joints, positions and rates), each evaluated independently by
// the claim (a simulation from x_i and a pass/fail test with a value). Certified when every sample passes and
// the bound says something (epsilon < verify::kMaxCertifiedEpsilon): with confidence 1 - beta the probability
// that a fresh state of the set fails is below epsilon = ln(1/beta)/N. Refuted at the lowest-index failing sample
// (its counterexample); inconclusive when a sample cannot be evaluated or when every sample passes but
// epsilon >= kMaxCertifiedEpsilon (too few samples for the confidence; dialogue evaluations, which screen and
// claim nothing, are exempt). A claim that checks_initial_state() is also evaluated at the task's initial state,
// which must pass as well (evidence.initial_state_run; re-simulated by every check). The evidence stores every sample's outcome (passed, value), so that a checker can
// compare.
//
// Recheck (the checker): the stored settings must be the checker's own (sample count and confidence at least the
// task's, the certificate seed it derives itself, the horizon, tolerance and initial-state set it derives from
// the task), every sample must have passed, epsilon is recomputed from N and beta and must be below
// kMaxCertifiedEpsilon, and a subset of the samples
// chosen by the checker (AuditOptions: at least 10 % and at least 8, drawn with the audit seed at check time) is
// re-simulated from the recorded seed: each outcome and value must agree.

#include <memory>
#include <string>

#include "exec/obligation.h"

namespace mcv::exec {

struct SampleOutcome {
  bool passed = false;
  bool evaluated = true;     // false: the sample could not be evaluated (integration failure): inconclusive
  double value = 0.0;        // the claim's measured quantity (error, level ratio, failed checks, ...)
  double time = 0.0;         // when it was worst (counterexamples)
  std::string what;          // a failure or an evaluation problem, in words
  Eigen::VectorXd state;     // the state at `time` (may be empty)
  Eigen::MatrixXd task_states;  // task-state trajectory for reports (p x record times; may be empty)
};

// Per-worker scratch space of a claim (plants, loops, integrators): one per thread.
class SampleWorker {
 public:
  virtual ~SampleWorker() = default;
};

// One claim about one design: built by SampledObligation::prepare from the context.
class SampledClaim {
 public:
  virtual ~SampledClaim() = default;
  virtual std::unique_ptr<SampleWorker> make_worker() const = 0;
  virtual SampleOutcome evaluate(SampleWorker& worker, const Eigen::VectorXd& x0) const = 0;
  // "every sampled run meets the task's success criterion", for the certified message.
  virtual std::string claim_text() const = 0;
  // The set the claim's states are drawn from: null for the task's initial-state set (CertificationContext::
  // initial_set), else the claim's own (e.g. safety_feasibility's boundary states; the claim then states it in
  // settings["initial_set"]), with its name for messages.
  virtual const verify::Set* sample_set() const { return nullptr; }
  virtual std::string set_text() const { return "the task's initial-state set"; }
  Json settings = Json::object();   // claim-specific settings (method, tolerance, ...), stated in the certificate
  Json evidence = Json::object();   // claim-specific evidence (e.g. the Lyapunov matrix)
  std::vector<double> record_times;  // times of SampleOutcome::task_states (reports)
};

class SampledObligation : public ObligationProcedure {
 public:
  bool sampled() const override { return true; }
  verify::Obligation discharge(CertificationContext& context) const final;
  Recheck recheck(CertificationContext& context, const verify::Obligation& stored,
                  const AuditOptions& audit) const final;

 protected:
  // The claim for the context's design; throws Error or returns null with `problem` set when it cannot be made.
  virtual std::unique_ptr<SampledClaim> prepare(const CertificationContext& context, std::string& problem) const = 0;
  // Whether this obligation's sample trajectories go into the report's plots.
  virtual bool records_trajectories() const { return false; }

 public:
  // Whether the claim is also evaluated, deterministically, at the task's initial state (the state the gated run
  // starts from; CertificationContext::x_init), beside the i.i.d. samples: a failure there refutes the claim
  // whatever the samples show, and the checker always re-simulates it. The i.i.d. bound is about a random state
  // of the set; this one is about the run that will execute.
  virtual bool checks_initial_state() const { return false; }
  // Whether the claim's states are drawn from the run set (CertificationContext::run_set: the initial-state set
  // times the task's scene uncertainty ranges) rather than the initial-state set: the obligations about the task's
  // runs, which evaluate each sample on a plant of its own scene (CertificationContext::run_from, task_of). Their
  // initial-state run is at the scene's own values. Ignored for a claim with its own sample_set().
  virtual bool draws_scene() const { return false; }
};

// Relative agreement required between a stored and a re-simulated sample value (same deterministic computation).
inline constexpr double kAuditRelTol = 1e-6;

}  // namespace mcv::exec
