#pragma once
// Certification of a compiled design (ARCHITECTURE.md "Proof obligations and the certificate"): every obligation
// its templates bring, discharged on the very ControlSystem that executes, on the real Simbody plant.
//
// Which obligations: plant_stability and interface for every design (whatever runs on a robot must be stable and
// well wired), plus those of the chosen templates (controllers/template.h TemplateInfo::obligations: the task
// model's, the task controller's, the tracking controller's), in the order
//   interface, riccati, model_stability, plant_stability, model_fidelity, region_of_attraction.
// An obligation a template brings that cannot be discharged for this design (for example model_fidelity for a
// task controller with internal state) ends inconclusive with the reason: the gate stays closed.
//
// How, for the balance kind of design (linear task model, stateless task and tracking controllers):
//   equilibrium   x_eq: the task's initial arm configuration with every object joint at its reference 0, at rest,
//                 refined by verify::find_equilibrium on the sampled-data plant loop (exec/plant_closed_loop.h).
//   interface     ports wired (compile_design has already checked the shapes) and ControlSystem::step finite and
//                 error-free at sampled plant states of a box around x_eq (arm joints +-0.1 rad, object joints
//                 +-max(0.5, 2 |initial deviation|), rates +-0.5 rad/s).
//   riccati, model_stability  (LQRController) verify::check_riccati / check_model_stability on the controller's
//                 own model (ZOH-discretized when it is a discrete design) and its Riccati solution.
//   plant_stability  verify::check_plant_semistability on the sampled-data plant loop at x_eq: the one-period ZOH
//                 map (a redundant arm holding its pose has a manifold of equilibria; see verify/semistability.h).
//   model_fidelity  verify::check_model_fidelity_from_plant: the task model closed by the task controller (held
//                 at the control period, as on the robot) against the executor's one-period map of the plant,
//                 from plant states sampled in the task's initial set (below); the task state of the plant is
//                 what the task converter computes (ControlStep::task_state).
//   region_of_attraction  sampled, in task space: from plant states sampled in the task's initial set, every
//                 trajectory of the executor's map must complete the horizon and end with
//                 V(z - z_eq) <= roa_contraction * max_i V(z_i(0) - z_eq), V(w) = w' P w with P from the Lyapunov
//                 equation of the task model's closed loop (A - B K)' P + P (A - B K) + I = 0. Together with
//                 plant_stability this is evidence, not a proof, that the initial set lies in the region of
//                 attraction: that the final level set lies in the basin of the local certificate is not checked
//                 (certification_limits() says so in every report).
//   initial set   the box around x_eq spanned by the task's initial deviation in the object joints (PolePin in
//                 [-0.1, 0.1] rad for tasks/balance.yaml), the arm at its initial configuration, at rest.
// Sample counts, confidence and horizons come from the task's obligations settings (exec/task_spec.h; for an
// obligation the task does not list, its defaults: 100 samples at confidence 0.99). Every sampled claim uses seed
// 1 and per-sample streams, so the outcome does not depend on the thread count.

#include <Eigen/Dense>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "exec/task_spec.h"
#include "synth/design_compiler.h"
#include "verify/obligations.h"

namespace mcv::synth {

struct CertifyOptions {
  int threads = 0;                 // workers for sampled claims (0: hardware concurrency); never changes results
  double fidelity_tolerance = 0.2; // normalized task-state error allowed (verify::FidelityOptions::tolerance)
  double roa_contraction = 1e-2;   // final task-state level relative to the largest initial one
  std::uint64_t seed = 1;
  // Called before each obligation is discharged with its name (progress lines); may be empty.
  std::function<void(const std::string&)> progress;
};

// Task-state trajectories of sampled runs, for reports.
struct SampledTaskTrajectories {
  std::vector<double> times;            // s
  std::vector<Eigen::MatrixXd> states;  // p x times.size() each; NaN after a trajectory stopped
  std::vector<std::string> labels;      // e.g. "sample 3"
};

struct CertificationOutcome {
  std::vector<verify::Obligation> obligations;
  Eigen::VectorXd x_eq;                  // plant equilibrium used (may be empty when none was found)
  Eigen::VectorXcd model_eigenvalues;    // eig(A - B K) of the task model (continuous), empty without one
  Eigen::VectorXcd plant_eigenvalues;    // eig(Phi) of the plant's one-period map at x_eq, empty when unavailable
  SampledTaskTrajectories sampled;       // from the region_of_attraction samples (at most 20)
  verify::ObligationStatus status() const;  // combine() over the obligations (inconclusive when empty)
  // The refuted and inconclusive obligations with their counterexamples, in words, for the designer.
  std::string findings() const;
};

// Discharges the obligations of `design` for `task` (see above). Throws InputError only for inconsistent
// arguments (a design compiled for another robot); every problem of the design itself is an obligation outcome.
CertificationOutcome certify_design(const CompiledDesign& design, const exec::TaskSpec& task,
                                    const CompileContext& context, const CertifyOptions& options = {});

// What certify_design does not check, in words, for the "What was not checked" section of reports.
std::vector<std::string> certification_limits();

}  // namespace mcv::synth
