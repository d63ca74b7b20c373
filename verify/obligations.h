#pragma once
// Proof obligations (ARCHITECTURE.md) and the generic functions that discharge them.
//
// Each discharge ends certified, refuted (with a counterexample when a state witnesses it: initial state, time,
// value) or inconclusive (with the reason), never a bare bool; `evidence` holds what a checker needs to recompute
// the claim (matrices, residuals, eigenvalues, sample statistics), `settings` the inputs that shaped it. Sampled
// claims carry N, seed, beta = 1 - confidence and epsilon = ln(1/beta)/N (sampling.h). Every sampled function
// uses per-sample random streams and stores results by sample index, so the outcome (JSON apart from "seconds")
// does not depend on the number of threads; a refutation reports the lowest-index failing sample.
// Bad arguments (sizes, empty callables, invalid options) throw InputError.

#include <Eigen/Dense>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/io.h"
#include "verify/closed_loop.h"
#include "verify/ensemble.h"
#include "verify/riccati.h"
#include "verify/sampling.h"

namespace mcv::verify {

enum class ObligationStatus { kCertified, kRefuted, kInconclusive };
const char* to_string(ObligationStatus s);  // "certified", "refuted", "inconclusive"
// Parses the names above; throws InputError naming `where` otherwise.
ObligationStatus obligation_status_from_string(const std::string& s, const std::string& where);
// The exit code of a status: 0 certified, 1 refuted, 3 inconclusive.
int exit_code_of(ObligationStatus s);
// Combination of several claims: refuted if any is refuted, else inconclusive if any is, else certified.
ObligationStatus combine(ObligationStatus a, ObligationStatus b);

struct Counterexample {
  Eigen::VectorXd initial_state;  // the sampled state that breaks the claim
  double time = 0.0;              // when (0 for static claims)
  double value = NAN;             // the offending value (phi, V, error, slack, ...)
  std::string what;               // what went wrong, in words
  Eigen::VectorXd state;          // the state at `time` (may be empty)
  Json to_json() const;
};

struct Obligation {
  std::string name;
  ObligationStatus status = ObligationStatus::kInconclusive;
  std::string message;
  std::optional<Counterexample> counterexample;
  Json evidence = Json::object();
  Json settings = Json::object();
  double seconds = 0.0;
  // {"name","status","message","counterexample"(if any),"evidence","settings","seconds"}
  Json to_json() const;
};

// Sample count, seed, beta and worker threads of a sampled claim (threads never change the result and are
// therefore not part of the settings JSON).
struct SamplingSettings {
  std::size_t samples = 500;
  std::uint64_t seed = 1;
  double beta = 1e-6;
  int threads = 1;
  void validate(const std::string& where) const;  // samples >= 1, beta in (0, 1), threads >= 0
  Json to_json() const;
};

// --- riccati -------------------------------------------------------------------------------------------------
// Tolerances of the Riccati obligation (also used by the certificate checker).
struct RiccatiCheckOptions {
  double residual_tol = 1e-9;   // relative residual (riccati_residual) must not exceed this
  double symmetry_tol = 1e-10;  // ||X - X'||_F <= tol * max(1, ||X||_F)
  double psd_tol = 1e-10;       // lambda_min(X) >= -tol * max(1, ||X||_2)
};
// Certified: the solver solved, the recomputed relative residual is below tolerance, X is symmetric PSD and
// eig(A - BK) is stable (open left half plane / unit disk). Refuted: no stabilizing solution (solver verdict) or
// a property fails. Inconclusive: the solver reported a numerical failure. Evidence: kind, A, B, Q, R, S (n x m,
// zeros when absent), X, K, residual_abs, residual_rel, symmetry_error, min_eigenvalue_X, closed_loop_eigenvalues.
Obligation check_riccati(RiccatiKind kind, const Eigen::Ref<const Eigen::MatrixXd>& A,
                         const Eigen::Ref<const Eigen::MatrixXd>& B, const Eigen::Ref<const Eigen::MatrixXd>& Q,
                         const Eigen::Ref<const Eigen::MatrixXd>& R, const Eigen::Ref<const Eigen::MatrixXd>& S,
                         const RiccatiResult& result, const RiccatiCheckOptions& options = {});

// The gain of a Riccati solution: CARE K = R^{-1} (B'X + S'); DARE K = (R + B'XB)^{-1} (B'XA + S') (m x n).
// S may be empty. Throws NumericalError when the matrix to invert is singular.
Eigen::MatrixXd riccati_gain(RiccatiKind kind, const Eigen::Ref<const Eigen::MatrixXd>& A,
                             const Eigen::Ref<const Eigen::MatrixXd>& B, const Eigen::Ref<const Eigen::MatrixXd>& R,
                             const Eigen::Ref<const Eigen::MatrixXd>& S, const Eigen::Ref<const Eigen::MatrixXd>& X);
const char* riccati_kind_name(RiccatiKind kind);  // "continuous", "discrete"

// --- model_stability -----------------------------------------------------------------------------------------
// eig(A - B K) in {Re < -margin} (continuous) or {|z| < 1 - margin} (discrete). Evidence: kind, A, B, K,
// eigenvalues, spectral_abscissa / spectral_radius, margin. Refuted carries the least stable eigenvalue and the
// real part of its eigenvector (normalised) as the counterexample direction.
Obligation check_model_stability(RiccatiKind kind, const Eigen::Ref<const Eigen::MatrixXd>& A,
                                 const Eigen::Ref<const Eigen::MatrixXd>& B, const Eigen::Ref<const Eigen::MatrixXd>& K,
                                 double margin = 0.0);

// --- plant_stability -----------------------------------------------------------------------------------------
struct PlantStabilityOptions {
  double margin = 0.0;            // continuous: abscissa < -margin; discrete maps: radius < 1 - margin
  double equilibrium_tol = 1e-6;  // ||residual at x_eq||_inf above this: inconclusive (not an equilibrium)
  double t = 0.0;
};
// Continuous loop: spectrum of dF/dx at x_eq. Sampled-data loop: the continuous spectrum of A_c + B_c K_x AND the
// spectral radius of the one-period ZOH map Phi = A_d + B_d K_x (both must hold). Discrete loop: spectral
// radius of the step map's Jacobian. Evidence: x_eq, residual, the matrices and their eigenvalues.
Obligation check_plant_stability(const ClosedLoop& loop, const Eigen::Ref<const Eigen::VectorXd>& x_eq,
                                 const PlantStabilityOptions& options = {});

// --- model_fidelity ------------------------------------------------------------------------------------------
// The task model (state z, dimension p) against the plant (state x): x0 = lift(z0), z = project(x).
struct FidelityMaps {
  std::function<void(const double* z, double* x)> lift;
  std::function<void(const double* x, double* z)> project;
};
struct FidelityOptions {
  SamplingSettings sampling;
  double horizon = 2.0;
  int time_points = 50;          // comparison times, uniform in (0, horizon]
  double tolerance = 0.2;        // allowed normalized error
  double scale_floor = 1e-6;     // floor of the normalization
  IntegratorOptions integrator;
};
// For each sampled z0: e = max_t ||z_model(t) - z_plant(t)|| / max(floor, max_t ||z_plant(t)||, ||z0||).
// Certified when every e <= tolerance; refuted (counterexample: z0, the time of the largest error, e) otherwise;
// inconclusive when an integration fails. Evidence: statistics, max and mean error.
Obligation check_model_fidelity(const ClosedLoop& model, const ClosedLoop& plant, const FidelityMaps& maps,
                                const Set& initial_task_states, const FidelityOptions& options);
// The same claim with the initial states sampled in the plant's state space and z0 = project(x0): for plants
// whose task state does not determine the state (a redundant arm holding its pose, a pole on a cart the arm
// carries), where a lift would have to invent the other coordinates. The counterexample's initial_state is z0,
// its state the plant's task state at the time of the largest error (`what` also gives the model's).
Obligation check_model_fidelity_from_plant(const ClosedLoop& model, const ClosedLoop& plant,
                                           const std::function<void(const double* x, double* z)>& project,
                                           const Set& initial_plant_states, const FidelityOptions& options);

// --- region_of_attraction ------------------------------------------------------------------------------------
struct RoaOptions {
  SamplingSettings sampling;     // trajectories from the initial set
  std::size_t level_samples = 500;  // uniform points of {V <= c} checked for decrease
  int directions = 128;          // radial scan: directions on the P-ellipsoid
  int radial_points = 40;        // geometric grid in sqrt(V) from 1e-4 r_max to r_max per direction
  double level_scale = 4.0;      // r_max^2 = level_scale * max V over the sampled initial states
  double horizon = 10.0;
  double divergence_factor = 1e6;  // V > divergence_factor * r_max^2 stops a trajectory as diverged
  IntegratorOptions integrator;
  IntegratorOptions map_integrator{IntegratorMethod::kAdams, 1e-10, 1e-12};  // one-period maps in the scan
  double t0 = 0.0;
};
// V(x) = (x - x_eq)' P (x - x_eq) with P from the Lyapunov equation of the linearization (M'P + PM + I = 0, or
// M'PM - P + I = 0 for the one-period / step map M). Level: the largest c (radial scan, then level_samples
// uniform points of {V <= c}, shrinking c below every failing point) such that sampled points have V_dot < 0
// (continuous) or V(Phi(x)) < V(x). Then sampled trajectories from `initial_set` must enter {V <= c} within
// the horizon. Refuted: the linearization is unstable, or a trajectory does not enter (counterexample: initial
// state, time, V reached); inconclusive: no level verified, or an integration failed.
Obligation check_region_of_attraction(const ClosedLoop& loop, const Eigen::Ref<const Eigen::VectorXd>& x_eq,
                                      const Set& initial_set, const RoaOptions& options);

// --- sampled set conditions ----------------------------------------------------------------------------------
enum class SignCondition { kNonPositive, kPositive };  // phi <= 0 / phi > 0
// Samples `set` and checks the sign condition of phi at every sample. Counterexample: the state and phi there.
Obligation check_sign_on_set(const std::string& name, const Set& set, const ScalarFunction& phi,
                             SignCondition condition, const SamplingSettings& sampling);

// --- safety_invariance ---------------------------------------------------------------------------------------
struct InvarianceOptions {
  SamplingSettings sampling;
  SafeSetSampler sampler;       // boundary-biased sampling of {phi <= 0} within the region
  double horizon = 10.0;
  double threshold = 0.0;       // a violation is phi > threshold
  IntegratorOptions integrator;
  double t0 = 0.0;
  bool stop_at_first_violation = true;
};
// Trajectories from sampled states of {phi <= 0} ∩ region (boundary-biased) never reach phi > threshold over the
// horizon (CVODE root finding on phi - threshold). Counterexample: initial state, the crossing time, phi there.
Obligation check_safety_invariance(const ClosedLoop& loop, const ScalarFunction& phi, const Set& region,
                                   const InvarianceOptions& options);

// Trajectories from sampled states of `initial_set` never enter `unsafe_set` (root finding on its margin).
// Counterexample: initial state, the entry time, the unsafe state reached (value: the set margin there).
Obligation check_unsafe_avoidance(const ClosedLoop& loop, const Set& initial_set, const Set& unsafe_set,
                                  const InvarianceOptions& options);

// --- safety_feasibility --------------------------------------------------------------------------------------
// Control-affine dynamics x' = f(x) + g(x) u: eval writes f (n) and g (n x m, column-major).
struct ControlAffineModel {
  int n = 0, m = 0;
  std::function<void(const double* x, double* f, double* g)> eval;
};
struct FeasibilityOptions {
  SamplingSettings sampling;
  SafeSetSampler sampler{0.05, 1.0};  // states on and near the boundary: phi in [-delta, 0]
  double eta = 0.0;
};
// At sampled states with phi in [-delta, 0] inside `region`, {u in [lo, hi] : L u <= S} is non-empty
// (safety_index.h). The states are i.i.d. uniform on that band when sampler.cover is set (an exact cover of the
// band, verify/level_set_cover.h), boundary-biased draws otherwise; settings.sampled_set says which, and the bound
// epsilon is over that distribution only. Counterexample: the state and the slack S - min L u (< 0).
Obligation check_safety_feasibility(const ControlAffineModel& model, const ScalarFunction& phi, const Set& region,
                                    const Eigen::Ref<const Eigen::VectorXd>& u_lower,
                                    const Eigen::Ref<const Eigen::VectorXd>& u_upper, const FeasibilityOptions& options);

// --- interface -----------------------------------------------------------------------------------------------
struct PortWiring {
  std::string port;
  bool wired = false;
  Eigen::Index expected_rows = 0, expected_cols = 0;
  Eigen::Index actual_rows = 0, actual_cols = 0;
};
struct ConverterCheck {
  std::string name;
  Eigen::Index rows = 0, cols = 1;  // expected output shape
  std::function<Eigen::MatrixXd(const Eigen::VectorXd& input)> evaluate;  // may throw
  std::vector<Eigen::VectorXd> inputs;                                    // sample inputs
};
// Refuted at the first unwired port, wrong shape, throwing converter, wrong output shape or non-finite output
// (counterexample: the converter input). Evidence: every port and converter checked.
Obligation check_interface(const std::vector<PortWiring>& ports, const std::vector<ConverterCheck>& converters);

}  // namespace mcv::verify
