// model_fidelity: the task model, closed by the task controller's linearization and held at the control period as
// on the robot, predicts the plant's task-state response: from plant states x0 sampled in the task's
// initial-state set, z0 = the task state the task converter computes at x0, the model's z(t) and the plant's
// (the executor's one-period map) agree over the horizon within the normalized tolerance
//   e = max_t ||z_model(t) - z_plant(t)|| / max(1e-6, ||z0||, max_t ||z_plant(t)||) <= tolerance.
// Catches sign errors and missing terms in designer-written matrices.

#include <algorithm>
#include <cmath>

#include "core/format.h"
#include "exec/obligations/registry.h"
#include "exec/sampled_obligation.h"
#include "verify/ensemble.h"

namespace mcv::exec {
namespace {

constexpr double kScaleFloor = 1e-6;  // normalization floor of the error (task states near zero)

std::unique_ptr<verify::ClosedLoop> model_loop(const TaskLoop& t, double period) {
  const controllers::LinearModel m = t.model;
  return verify::make_sampled_data_loop(
      m.n_states(), m.n_inputs(), period,
      [m](double, const double* z, const double* u, double* zdot) {
        Eigen::Map<Eigen::VectorXd>(zdot, m.n_states()) =
            m.A * (Eigen::Map<const Eigen::VectorXd>(z, m.n_states()) - m.x0) +
            m.B * (Eigen::Map<const Eigen::VectorXd>(u, m.n_inputs()) - m.u0);
      },
      [K = t.K, z_eq = t.z_eq, u_eq = t.u_eq, p = m.n_states(), q = m.n_inputs()](double, const double* z, double* u) {
        Eigen::Map<Eigen::VectorXd>(u, q) = u_eq + K * (Eigen::Map<const Eigen::VectorXd>(z, p) - z_eq);
      },
      "task model closed by the task controller (sampled-data)");
}

struct FidelityWorker final : SampleWorker {
  FidelityWorker(const CertificationContext& c, const verify::ClosedLoop& model_loop)
      : plant(c.discrete->clone()),
        model(model_loop.clone()),
        probe(c.design.system, c.spec),
        plant_run(*plant, {}, verify::IntegratorOptions{}),
        model_run(*model, {}, verify::IntegratorOptions{verify::IntegratorMethod::kAdams, 1e-8, 1e-10}) {}
  std::unique_ptr<verify::ClosedLoop> plant, model;
  StateProbe probe;
  verify::TrajectoryIntegrator plant_run, model_run;
};

class FidelityClaim final : public SampledClaim {
 public:
  FidelityClaim(const CertificationContext& c, double horizon, double tolerance)
      : c_(c), model_(model_loop(c.task_loop, c.period)), tolerance_(tolerance) {
    const int points = std::max(10, static_cast<int>(std::lround(horizon * 50.0)));
    for (int k = 1; k <= points; ++k) record_times.push_back(horizon * k / points);
    settings["time_points"] = points;
    settings["method"] = "task model (linear, ZOH at the control period) against the executor's one-period map";
  }
  std::unique_ptr<SampleWorker> make_worker() const override { return std::make_unique<FidelityWorker>(c_, *model_); }
  std::string claim_text() const override {
    return "the task model predicts the plant's task state within normalized error " + format_number(tolerance_);
  }

  SampleOutcome evaluate(SampleWorker& worker, const Eigen::VectorXd& x0) const override {
    auto& w = static_cast<FidelityWorker&>(worker);
    SampleOutcome o;
    const Eigen::VectorXd z0 = w.probe.step_at(x0.data()).task_state;
    const double T = record_times.back();
    const verify::TrajectoryResult a = w.model_run.run(z0, 0.0, T, record_times);
    const verify::TrajectoryResult b = w.plant_run.run(x0, 0.0, T, record_times);
    if (a.status != verify::TrajectoryStatus::kCompleted || b.status != verify::TrajectoryStatus::kCompleted) {
      o.evaluated = false;
      o.what = "integration failed: " + (a.status != verify::TrajectoryStatus::kCompleted ? a.message : b.message);
      return o;
    }
    double err = 0.0, scale = std::max(kScaleFloor, z0.norm());
    for (std::size_t k = 0; k < record_times.size(); ++k) {
      const Eigen::VectorXd z = w.probe.step_at(b.recorded.col(static_cast<Eigen::Index>(k)).data()).task_state;
      scale = std::max(scale, z.norm());
      const double e = (a.recorded.col(static_cast<Eigen::Index>(k)) - z).norm();
      if (e > err) {
        err = e;
        o.time = record_times[k];
        o.state = z;
      }
    }
    o.value = err / scale;
    o.passed = o.value <= tolerance_;
    if (!o.passed)
      o.what = "normalized error between the task model's and the plant's task-state response " +
               format_number(o.value) + " exceeds " + format_number(tolerance_) + " (at t = " + format_number(o.time) +
               " s the plant has z = " + format_vector(o.state) + "; z(0) = " + format_vector(z0) + ")";
    return o;
  }

 private:
  const CertificationContext& c_;
  std::unique_ptr<verify::ClosedLoop> model_;
  double tolerance_;
};

class ModelFidelityObligation final : public SampledObligation {
 public:
  const char* name() const override { return "model_fidelity"; }
  const char* summary() const override {
    return "the task model closed by the task controller predicts the plant's task-state response from i.i.d. "
           "samples of the initial-state set over the horizon, within a normalized tolerance";
  }
  bool has_tolerance() const override { return true; }
  ObligationSettings defaults(const TaskSpec& task) const override {
    ObligationSettings s = SampledObligation::defaults(task);
    s.horizon = 1.0;
    s.tolerance = 0.2;
    return s;
  }

 protected:
  std::unique_ptr<SampledClaim> prepare(const CertificationContext& c, std::string& problem) const override {
    problem = c.trajectory_problem();
    if (!problem.empty()) return nullptr;
    const ObligationSettings s = c.settings_of(*this);
    return std::make_unique<FidelityClaim>(c, s.horizon, s.tolerance);
  }
};

}  // namespace

const ObligationProcedure& model_fidelity_obligation() {
  static const ModelFidelityObligation o;
  return o;
}

}  // namespace mcv::exec
