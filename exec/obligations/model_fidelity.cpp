// model_fidelity: the task model, closed by the task controller's linearization and held at the control period as
// on the robot, predicts the plant's task-state response once the tracking controller realizes the task
// controller's command. From plant states x0 sampled in the task's initial-state set, the plant (the executor's
// one-period map) runs over [0, ts + H]; the model starts at the task state the task converter computes at the
// plant's state at ts, and the two agree over [ts, ts + H] within the normalized tolerance
//   e = max_t ||z_model(t) - z_plant(t)|| / max(1e-6, ||z_plant(ts)||, max_t ||z_plant(t)||) <= tolerance.
// ts is the tracking transient: the tracking controller's own error settling time (Controller::
// error_settling_time, 5 %) rounded up to whole control periods, 0 when the tracking controller's error dynamics
// are not model-exact (then the claim holds from the sampled state itself). Why: a sampled state perturbs the
// arm in directions the task state does not see (e.g. the pose axes of a hybrid controller); their transient is
// the tracking loop's, not a fault of the task model, and from a small task state it alone can exceed any
// relative tolerance (issue 12: the verifier ablation's one falsely refuted correct design). Catches sign errors
// and missing terms in designer-written matrices.

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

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

// The tracking transient ts (see above) and where it comes from, in words.
struct Transient {
  double seconds = 0.0;
  std::string source;
};

Transient tracking_transient(const CertificationContext& c) {
  const controllers::Controller& tracking = c.design.system->tracking_controller();
  const std::optional<double> settle = tracking.error_settling_time();
  if (!settle)
    return {0.0, tracking.info().name + "'s error dynamics are not model-exact: the claim holds from the sampled state"};
  const double periods = std::ceil(*settle / c.period - 1e-9);
  return {periods * c.period, "5 % settling time " + format_number(*settle) + " s of " + tracking.info().name +
                                  "'s model-exact error dynamics, rounded up to " +
                                  std::to_string(std::lround(periods)) + " control periods"};
}

class FidelityClaim final : public SampledClaim {
 public:
  FidelityClaim(const CertificationContext& c, double horizon, double tolerance)
      : c_(c), model_(model_loop(c.task_loop, c.period)), tolerance_(tolerance), transient_(tracking_transient(c)) {
    const int points = std::max(10, static_cast<int>(std::lround(horizon * 50.0)));
    for (int k = 1; k <= points; ++k) record_times.push_back(horizon * k / points);
    settings["time_points"] = points;
    settings["method"] = "task model (linear, ZOH at the control period) against the executor's one-period map";
    settings["transient_seconds"] = transient_.seconds;
    settings["transient"] = transient_.source;
  }
  std::unique_ptr<SampleWorker> make_worker() const override { return std::make_unique<FidelityWorker>(c_, *model_); }
  std::string claim_text() const override {
    return "after the tracking transient (" + format_number(transient_.seconds) +
           " s) the task model predicts the plant's task state within normalized error " + format_number(tolerance_);
  }

  SampleOutcome evaluate(SampleWorker& worker, const Eigen::VectorXd& x0) const override {
    auto& w = static_cast<FidelityWorker&>(worker);
    SampleOutcome o;
    const double ts = transient_.seconds, H = record_times.back();
    std::vector<double> plant_times{ts};  // the plant at ts, then at ts + record_times
    for (double t : record_times) plant_times.push_back(ts + t);
    const verify::TrajectoryResult b = w.plant_run.run(x0, 0.0, ts + H, plant_times);
    if (b.status != verify::TrajectoryStatus::kCompleted) return not_evaluated(b);
    const Eigen::VectorXd z0 = w.probe.step_at(b.recorded.col(0).data()).task_state;
    const verify::TrajectoryResult a = w.model_run.run(z0, 0.0, H, record_times);
    if (a.status != verify::TrajectoryStatus::kCompleted) return not_evaluated(a);
    double err = 0.0, scale = std::max(kScaleFloor, z0.norm());
    for (std::size_t k = 0; k < record_times.size(); ++k) {
      const auto i = static_cast<Eigen::Index>(k);
      const Eigen::VectorXd z = w.probe.step_at(b.recorded.col(i + 1).data()).task_state;
      scale = std::max(scale, z.norm());
      const double e = (a.recorded.col(i) - z).norm();
      if (e > err) {
        err = e;
        o.time = ts + record_times[k];
        o.state = z;
      }
    }
    o.value = err / scale;
    o.passed = o.value <= tolerance_;
    if (!o.passed)
      o.what = "normalized error between the task model's and the plant's task-state response " +
               format_number(o.value) + " exceeds " + format_number(tolerance_) + " (at t = " + format_number(o.time) +
               " s the plant has z = " + format_vector(o.state) + "; the model started at t = " + format_number(ts) +
               " s from z = " + format_vector(z0) + ")";
    return o;
  }

 private:
  static SampleOutcome not_evaluated(const verify::TrajectoryResult& r) {
    SampleOutcome o;
    o.evaluated = false;
    o.what = "integration failed: " + r.message;
    return o;
  }
  const CertificationContext& c_;
  std::unique_ptr<verify::ClosedLoop> model_;
  double tolerance_;
  Transient transient_;
};

class ModelFidelityObligation final : public SampledObligation {
 public:
  const char* name() const override { return "model_fidelity"; }
  const char* summary() const override {
    return "the task model closed by the task controller predicts the plant's task-state response from i.i.d. "
           "samples of the initial-state set over the horizon after the tracking controller's settling time, within "
           "a normalized tolerance";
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
