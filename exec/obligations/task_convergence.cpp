// task_convergence (formerly called region_of_attraction in synthesis, which it is not): from plant states x0
// sampled in the task's initial-state set, the executor's closed loop runs over the horizon and the task state
// contracts in the task model's Lyapunov function V(z) = (z - z_eq)' P (z - z_eq), (A + B K)' P + P (A + B K) + I = 0:
//   V(z(T)) <= tolerance * V(z(0))   (or V(z(T)) <= kLevelFloor, the task state at z_eq to round-off).
// A sampled convergence claim in task space, not a region of attraction: no sublevel set of a Lyapunov function
// of the full plant state is certified (the redundant arm's manifold of equilibria has none). The certificate's
// "method" says so.

#include <cmath>

#include "core/format.h"
#include "exec/obligations/registry.h"
#include "exec/sampled_obligation.h"
#include "verify/ensemble.h"
#include "verify/lyapunov.h"

namespace mcv::exec {
namespace {

constexpr double kLevelFloor = 1e-14;  // V at the equilibrium to round-off
constexpr int kRecordPoints = 100;     // recorded task states per trajectory (reports)

struct ConvergenceWorker final : SampleWorker {
  explicit ConvergenceWorker(const CertificationContext& c)
      : loop(c.discrete->clone()), probe(c.design.system, c.spec), run(*loop, {}, verify::IntegratorOptions{}) {}
  std::unique_ptr<verify::ClosedLoop> loop;
  StateProbe probe;
  verify::TrajectoryIntegrator run;
};

class ConvergenceClaim final : public SampledClaim {
 public:
  ConvergenceClaim(const CertificationContext& c, const Eigen::MatrixXd& P, double horizon, double tolerance)
      : c_(c), P_(P), tolerance_(tolerance) {
    for (int k = 0; k <= kRecordPoints; ++k) record_times.push_back(horizon * k / kRecordPoints);
    settings["method"] = "sampled task-space contraction of V(z) = (z - z_eq)' P (z - z_eq) along executor runs; "
                         "not a region-of-attraction certificate";
    evidence["P"] = matrix_to_json(P);
    evidence["z_eq"] = vector_to_json(c.task_loop.z_eq);
  }
  std::unique_ptr<SampleWorker> make_worker() const override { return std::make_unique<ConvergenceWorker>(c_); }
  std::string claim_text() const override {
    return "the task state contracts to V(z(T)) <= " + format_number(tolerance_) + " V(z(0))";
  }

  SampleOutcome evaluate(SampleWorker& worker, const Eigen::VectorXd& x0) const override {
    auto& w = static_cast<ConvergenceWorker&>(worker);
    SampleOutcome o;
    const verify::TrajectoryResult r = w.run.run(x0, 0.0, record_times.back(), record_times);
    o.task_states = Eigen::MatrixXd::Constant(c_.task_loop.z_eq.size(), r.recorded.cols(), NAN);
    for (Eigen::Index k = 0; k < r.recorded.cols(); ++k)
      if (r.recorded.col(k).allFinite()) o.task_states.col(k) = w.probe.step_at(r.recorded.col(k).data()).task_state;
    if (r.status != verify::TrajectoryStatus::kCompleted) {
      o.evaluated = false;
      o.what = "integration failed: " + r.message;
      return o;
    }
    const double v0 = V(o.task_states.col(0)), vT = V(o.task_states.col(o.task_states.cols() - 1));
    o.value = vT / std::max(v0, 1e-300);
    o.time = record_times.back();
    o.state = o.task_states.col(o.task_states.cols() - 1);
    o.passed = vT <= tolerance_ * v0 || vT <= kLevelFloor;
    if (!o.passed)
      o.what = "the task state did not contract: V(z(" + format_number(o.time) + " s)) / V(z(0)) = " +
               format_number(o.value) + " > " + format_number(tolerance_) + "; z(end) = " + format_vector(o.state);
    return o;
  }

 private:
  double V(const Eigen::VectorXd& z) const { return (z - c_.task_loop.z_eq).dot(P_ * (z - c_.task_loop.z_eq)); }
  const CertificationContext& c_;
  Eigen::MatrixXd P_;
  double tolerance_;
};

class TaskConvergenceObligation final : public SampledObligation {
 public:
  const char* name() const override { return "task_convergence"; }
  const char* summary() const override {
    return "executor runs from i.i.d. samples of the initial-state set contract in the task model's Lyapunov "
           "function within the horizon (a sampled task-space claim, not a region of attraction)";
  }
  bool has_tolerance() const override { return true; }
  ObligationSettings defaults(const TaskSpec& task) const override {
    ObligationSettings s = SampledObligation::defaults(task);
    s.tolerance = 1e-2;
    return s;
  }

 protected:
  bool records_trajectories() const override { return true; }
  std::unique_ptr<SampledClaim> prepare(const CertificationContext& c, std::string& problem) const override {
    problem = c.trajectory_problem();
    if (!problem.empty()) return nullptr;
    if (c.model_eigenvalues.real().maxCoeff() >= 0.0) {
      problem = "the task model's closed loop is not stable (spectral abscissa " +
                format_number(c.model_eigenvalues.real().maxCoeff()) + "): no Lyapunov function";
      return nullptr;
    }
    const Eigen::MatrixXd Acl = c.task_loop.model.A + c.task_loop.model.B * c.task_loop.K;
    const Eigen::MatrixXd P =
        verify::solve_continuous_lyapunov(Acl.transpose(), Eigen::MatrixXd::Identity(Acl.rows(), Acl.cols()));
    const ObligationSettings s = c.settings_of(*this);
    return std::make_unique<ConvergenceClaim>(c, P, s.horizon, s.tolerance);
  }
};

}  // namespace

const ObligationProcedure& task_convergence_obligation() {
  static const TaskConvergenceObligation o;
  return o;
}

}  // namespace mcv::exec
