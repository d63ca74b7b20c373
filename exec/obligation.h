#pragma once
// Proof obligations as registered objects (ARCHITECTURE.md "Proof obligations and the certificate").
//
// An ObligationProcedure has a name, settings with defaults and validation (the task file's `obligations:`
// entries, exec/task_spec.h), `discharge` (produce the evidence and a status for a design on the task's plant)
// and `recheck` (re-derive that evidence from the design and the task and compare it with a stored obligation).
// Certification and checking are loops over the registry; adding an obligation is one file under
// exec/obligations/ and one line in exec/obligations/registry.cpp.
//
// Which obligations a design must discharge (required_obligations): those its templates bring
// (controllers::TemplateInfo::obligations of its task model, task controller and tracking controller) and those
// every task brings: interface, plant_stability (whatever runs on a robot must be well wired and stable) and
// task_success (the task's success criterion from its initial-state set), plus those its success kind brings
// (exec/success.h SuccessKind::obligations: every arm skill's kind brings actuator_limits, the runs keeping the
// arm's joints within the robot's velocity and position limits; pick_and_place also collision_free). Missing means
// not certified.
//
// Sample streams (what makes a sampled bound hold): a claim's samples are i.i.d. uniform draws from the task's
// initial-state set, column i from sample_stream(seed, i). In a dialogue (kDialogue) the seed comes from the
// dialogue's own stream, and counterexamples shown to the designer come from it; the certificate (kCertificate)
// uses certificate_seed(), a function of the design's and the task's SHA-256 and the obligation's name: drawn
// only once the design is fixed, never used in a dialogue, and recomputable by the checker, which refuses any
// other seed. An obligation whose claim is about the same runs as another's may draw that one's stream
// (ObligationProcedure::sample_stream: actuator_limits draws task_success's): both claims are then made on the same
// i.i.d. samples (each bound holds on its own), and CertificationContext::run_from computes each run once.

#include <Eigen/Dense>
#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "controllers/model_templates.h"
#include "exec/control_system.h"
#include "exec/executor.h"
#include "exec/task_spec.h"
#include "models/plant.h"
#include "verify/closed_loop.h"
#include "verify/obligations.h"
#include "verify/sampling.h"

namespace mcv::exec {

// What obligations see of a compiled design (synth::CompiledDesign without the language parts).
struct DesignUnderTest {
  std::shared_ptr<const ControlSystem> system;
  controllers::Model task_model;
  std::string task_controller_template;      // registry name, "" without a task controller
  std::string tracking_controller_template;  // registry name
  std::vector<std::string> task_converter_defs, tracking_converter_defs;  // ports wired by a def
  models::Measurements sample;               // measurements at the task's initial state
};

enum class SampleStream { kDialogue, kCertificate };
const char* to_string(SampleStream s);  // "dialogue", "certificate"

// The seed of obligation `name`'s samples in a certificate: the first 8 bytes of
// SHA-256("mcverify certificate samples\n" design_sha256 "\n" task_sha256 "\n" name).
std::uint64_t certificate_seed(const std::string& design_sha256, const std::string& task_sha256,
                               const std::string& name);
// The seed of a dialogue evaluation: mix of the dialogue seed and the obligation's name (never a certificate
// seed, which needs a SHA-256 preimage).
std::uint64_t dialogue_seed(std::uint64_t seed, const std::string& name);

inline constexpr std::size_t kMinDialogueSamples = 2;

struct CertificationSettings {
  int threads = 0;  // workers for sampled claims (0: hardware concurrency); never changes results
  SampleStream stream = SampleStream::kCertificate;
  std::uint64_t dialogue_seed = 1;           // kDialogue only
  // kDialogue only: the fraction of the task's sample counts a dialogue evaluation draws (at least
  // kMinDialogueSamples, at most all): dialogue evaluations guide the designer; only the certificate's full counts
  // support its bounds.
  double dialogue_sample_fraction = 1.0;
  std::string design_sha256, task_sha256;    // kCertificate: the seeds' source
  std::function<void(const std::string&)> progress;  // before each obligation; may be empty
  // Wall-time budget of each obligation's discharge in seconds (0: none; core/interrupt.h ScopedDeadline):
  // past it the obligation is inconclusive with the reason, never certified (issue 15).
  double obligation_budget = 0.0;
};

// Task-state trajectories of sampled runs, for reports.
struct SampledTaskTrajectories {
  std::vector<double> times;            // s
  std::vector<Eigen::MatrixXd> states;  // p x times.size() each; NaN after a trajectory stopped
  std::vector<std::string> labels;      // e.g. "sample 3"
};

// The linear task model closed by the task controller's linearization at z_eq (exact for LQRController).
struct TaskLoop {
  controllers::LinearModel model;
  Eigen::VectorXd z_eq, u_eq;
  Eigen::MatrixXd K;    // du/dz at z_eq (m x p): u = u_eq + K (z - z_eq)
  std::string problem;  // why there is none (empty when there is one)
};

// The ControlSystem evaluated at plant states (task state, torques). One plant and one workspace; not thread
// safe (one per worker, or behind the context's mutex).
class StateProbe {
 public:
  StateProbe(std::shared_ptr<const ControlSystem> system, const models::PlantSpec& spec);
  ControlStep step_at(const double* x);
  // What the converters return at x (ControlSystem::converter_outputs), before any port check.
  ControlSystem::ConverterOutputs converter_outputs_at(const double* x);
  const models::Plant& plant() const { return plant_; }

 private:
  void measure_at(const double* x);
  std::shared_ptr<const ControlSystem> system_;
  models::Plant plant_;
  ControlSystem::Workspace ws_;
  ControlSystemState state_;
  models::Measurements y_;
};

class ObligationProcedure;

// Everything obligations share for one design on one task, computed once by the constructor: the plant closed
// loops (sampled-data and the executor's one-period map), the equilibrium, the task loop, the initial-state set.
// The producer and the checker build it the same way from the design and the task; nothing in it comes from a
// certificate.
class CertificationContext {
 public:
  CertificationContext(const DesignUnderTest& design, const TaskSpec& task, CertificationSettings settings);
  // The context keeps references to the design and the task: temporaries would dangle.
  CertificationContext(DesignUnderTest&&, const TaskSpec&, CertificationSettings) = delete;
  CertificationContext(const DesignUnderTest&, TaskSpec&&, CertificationSettings) = delete;

  const DesignUnderTest& design;
  const TaskSpec& task;
  const CertificationSettings settings;
  models::PlantSpec spec;
  double period = 0.0;
  int nq = 0, n = 0, n_arm = 0;
  Eigen::VectorXd x_init;                 // the task's initial state [q0; 0]
  Eigen::VectorXd set_lower, set_upper;   // the initial-state set (TaskSpec::initial_box)
  std::unique_ptr<verify::Set> initial_set;
  // The set the run obligations draw from (SampledObligation::draws_scene): the initial-state set times the
  // task's scene uncertainty ranges ([q; qdot; scene values], TaskSpec::uncertainty; with none, the initial-state
  // set itself), and the task's initial state with the scene's own values.
  std::unique_ptr<verify::Set> run_set;
  Eigen::VectorXd x_init_run;
  std::unique_ptr<verify::ClosedLoop> sampled, discrete;  // null when loop_problem is set
  std::string loop_problem;
  Eigen::VectorXd x_eq;                   // the plant loop's equilibrium near the reference state
  std::string equilibrium_problem;
  TaskLoop task_loop;
  Eigen::VectorXcd model_eigenvalues;     // eig(A + B K) of the task loop, empty without one

  // Outputs for reports, filled by the obligations that compute them.
  Eigen::VectorXcd plant_eigenvalues;
  // Set by certify() when an obligation ran out of its time budget (the design is too slow to check).
  bool budget_exhausted = false;
  SampledTaskTrajectories sampled_trajectories;

  // The task's settings of `procedure` (its defaults when the task does not list it).
  ObligationSettings settings_of(const ObligationProcedure& procedure) const;
  // Sampling settings (samples, beta, threads) and the seed of this context's stream.
  verify::SamplingSettings sampling_of(const ObligationProcedure& procedure) const;
  // JSON description of the initial-state set (box bounds, coordinate names), stated in every sampled claim.
  Json initial_set_json() const;
  Json run_set_json() const;  // the same for run_set (initial_set_json() when the task declares no uncertainty)
  // The task as a run sample x (of run_set) states it: its scene with the sample's uncertain values; the
  // context's task itself when x is a plant state only or carries the scene's own values.
  std::shared_ptr<const TaskSpec> task_of(const Eigen::VectorXd& x) const;
  // The control system at plant state x (thread safe: one probe behind a mutex).
  ControlStep step_at(const double* x) const;
  Eigen::VectorXd task_state_at(const Eigen::VectorXd& x) const { return step_at(x.data()).task_state; }
  // The loop the sampled trajectory claims need (the executor's map and a linear task loop) or why not.
  std::string trajectory_problem() const;
  // The run of the design over the task's duration from plant state x0 (run_task_from on `plant`, a plant of
  // `spec`), computed once per context and shared by the claims that evaluate the same runs (thread safe; runs are
  // deterministic in x0, which the checker's audit relies on too). x0 may be a sample of run_set: then the run is
  // on a plant of task_of(x0)'s scene (`plant` when that is the task's own). Throws what run_task_from throws (not
  // kept).
  std::shared_ptr<const RunResult> run_from(models::Plant& plant, const Eigen::VectorXd& x0) const;
  std::size_t runs_simulated() const;  // how many distinct runs run_from has simulated

 private:
  std::unique_ptr<StateProbe> probe_;
  mutable std::mutex mutex_;
  mutable std::mutex runs_mutex_;
  mutable std::map<std::string, std::shared_ptr<const RunResult>> runs_;  // key: the bytes of x0
};

// What a recheck found: mismatches make the certificate fail; verified lists what was recomputed and agreed.
struct Recheck {
  std::vector<std::string> mismatches;
  std::vector<std::string> verified;
};

// Options of the checker's audit of sampled claims.
struct AuditOptions {
  std::uint64_t seed = 0;     // which samples to re-simulate (the checker draws it at check time)
  double fraction = 0.10;     // at least this fraction of a claim's samples ...
  std::size_t minimum = 8;    // ... and at least this many (all when fewer)
  int threads = 0;
};

class ObligationProcedure {
 public:
  virtual ~ObligationProcedure() = default;
  virtual const char* name() const = 0;
  virtual const char* summary() const = 0;  // what it checks and what it does not, in a sentence or two
  virtual bool sampled() const { return false; }
  virtual bool has_tolerance() const { return false; }
  virtual bool has_horizon() const { return true; }  // task_success runs the task's duration: no horizon
  // The name whose seed this obligation's samples come from (its own by default; see "Sample streams" above).
  virtual const char* sample_stream() const { return name(); }
  // Defaults of the task's settings (samples, confidence, horizon, tolerance) for `task`.
  virtual ObligationSettings defaults(const TaskSpec& task) const;
  // Evidence and status for the design of `context`. Problems of the design are outcomes, never exceptions
  // (an Error thrown inside becomes inconclusive in certify()).
  virtual verify::Obligation discharge(CertificationContext& context) const = 0;
  // Re-derives the evidence of `stored` from the design and the task (the checker's own context, tolerances
  // and settings) and compares; the default discharges again and requires a certified result whose evidence
  // equals the stored evidence (numbers within kEvidenceRelTol).
  virtual Recheck recheck(CertificationContext& context, const verify::Obligation& stored,
                          const AuditOptions& audit) const;
};

// Relative tolerance (floor 1e-12 absolute) between stored and recomputed deterministic evidence: both come from
// the same deterministic computation on the same inputs, so anything above round-off is a different claim.
inline constexpr double kEvidenceRelTol = 1e-9;

// Differences between two evidence JSON values (numbers within kEvidenceRelTol), as "path: stored vs
// recomputed" lines; `path` prefixes them.
std::vector<std::string> evidence_differences(const Json& stored, const Json& recomputed, const std::string& path);

// The registry, in certification order; find_obligation returns null for an unknown name.
const std::vector<const ObligationProcedure*>& obligation_registry();
const ObligationProcedure* find_obligation(const std::string& name);
std::string obligation_names();  // "interface, riccati, ..." for messages

// The obligations every task brings, whatever the design (its success kind may bring more).
inline constexpr std::array<const char*, 3> kTaskObligations = {"interface", "plant_stability", "task_success"};

// The registry names of the templates `design` is built from: its task model's template (the model template of its
// model kind), its task controller's (when it has one) and its tracking controller's.
std::vector<std::string> design_templates(const DesignUnderTest& design);

// A registered obligation that `design` need not discharge on `task`, and why in words (which templates would
// bring it, which the design uses, whether the task file sets it anyway).
struct NotRequired {
  std::string name, reason;
};
std::vector<NotRequired> not_required_obligations(const DesignUnderTest& design, const TaskSpec& task);

// The obligations `design` must discharge on `task` (see above), in registry order. An obligation a template
// names that is not registered is kept (certify() reports it inconclusive: no procedure).
std::vector<std::string> required_obligations(const DesignUnderTest& design, const TaskSpec& task);

// Discharges every required obligation; the outcomes in registry order.
std::vector<verify::Obligation> certify(CertificationContext& context);

// The re-deriving checker: every required obligation must be present and certified in `obligations`, and each
// one's recheck must agree. Obligations in the certificate that are not required are listed as ignored.
Recheck check_obligations(CertificationContext& context, const std::vector<verify::Obligation>& obligations,
                          const AuditOptions& audit);

}  // namespace mcv::exec
