// safety_invariance: from states drawn i.i.d. from the boundary layer B of the design's SafeController
// (safe_set_boundary.h, not carrying: the carried object's phase is left out, since the design's converters, not
// the state, decide what the controller protects), the real sampled-data closed loop (the design's ControlSystem
// through the executor at the task's control rate, zero-order hold, on the task's Simbody plant) keeps
// max phi <= tolerance (default 0) over the horizon, phi the controller's own index over every capsule-obstacle
// pair: at every tick, and between ticks wherever phi at either end of an interval is within kSubtickBand of
// the limit, at kSubtickPoints interior points of the cubic Hermite interpolant of the recorded (q, qdot) (the
// plant's motion between ticks to fourth order in the period; a stated approximation of the continuous motion,
// not a bound). The value of a sample is its largest phi (m^2); a run that stops early (diverged) is not
// evaluated. A violation names the pair-level limit, the time and phi.

#include <algorithm>
#include <cmath>

#include "controllers/safe_controller.h"
#include "core/format.h"
#include "exec/obligations/registry.h"
#include "exec/obligations/safe_set_boundary.h"
#include "exec/sampled_obligation.h"
#include "exec/task_run.h"

namespace mcv::exec {
namespace {

constexpr double kSubtickBand = 1e-3;  // m^2: intervals with phi above tolerance - this at an end are refined
constexpr int kSubtickPoints = 3;       // interior points per refined interval (s = 1/4, 1/2, 3/4)

struct InvarianceWorker final : SampleWorker {
  InvarianceWorker(const models::PlantSpec& spec, const controllers::SafeController& c)
      : plant(spec), ws(c.make_workspace()) {}
  models::Plant plant;
  std::unique_ptr<controllers::ControllerWorkspace> ws;
};

// The cubic Hermite interpolant between (q0, v0) and (q1, v1) over period T at fraction s: position and rate.
void hermite(const Eigen::VectorXd& q0, const Eigen::VectorXd& v0, const Eigen::VectorXd& q1,
             const Eigen::VectorXd& v1, double T, double s, Eigen::VectorXd& q, Eigen::VectorXd& v) {
  const double s2 = s * s, s3 = s2 * s;
  q = (2 * s3 - 3 * s2 + 1) * q0 + (s3 - 2 * s2 + s) * T * v0 + (-2 * s3 + 3 * s2) * q1 + (s3 - s2) * T * v1;
  v = ((6 * s2 - 6 * s) * q0 + (3 * s2 - 4 * s + 1) * T * v0 + (-6 * s2 + 6 * s) * q1 + (3 * s2 - 2 * s) * T * v1) / T;
}

class InvarianceClaim final : public SampledClaim {
 public:
  InvarianceClaim(const CertificationContext& c, const controllers::SafeController& safe, const models::Plant& plant,
                  bool carries, double horizon, double tolerance)
      : c_(c), safe_(safe), set_(safe, plant, carries, false), n_(plant.n_arm()), horizon_(horizon),
        tolerance_(tolerance) {
    settings["initial_set"] = set_.to_json();
    settings["method"] = "executor runs of the horizon from each boundary state; the controller's max phi at every "
                         "tick and at 3 interior points of the cubic Hermite interpolant of intervals within 1e-3 "
                         "m^2 of the limit";
  }
  std::unique_ptr<SampleWorker> make_worker() const override {
    return std::make_unique<InvarianceWorker>(c_.spec, safe_);
  }
  std::string claim_text() const override {
    return "every sampled run from the safe set's boundary keeps max phi <= " + format_number(tolerance_) +
           " m^2 over " + format_number(horizon_) + " s, at and between the ticks";
  }
  const verify::Set* sample_set() const override { return &set_; }
  std::string set_text() const override { return "the safe set's boundary states (not carrying)"; }

  SampleOutcome evaluate(SampleWorker& w, const Eigen::VectorXd& x) const override {
    if (!x.allFinite()) return undrawn_boundary_state();
    SampleOutcome o;
    auto& worker = static_cast<InvarianceWorker&>(w);
    worker.plant.set_time(0.0);
    worker.plant.set_state(x.head(n_), x.segment(n_, n_));
    RunOptions options = run_options(c_.task);
    options.duration = horizon_;
    const RunResult run = exec::run(*c_.design.system, worker.plant, options);
    o.value = -INFINITY;
    const auto& ticks = run.trajectory.samples;
    auto consider = [&](double t, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
      const double phi = safe_.max_phi_at(q, v, false, worker.ws.get());
      if (!(phi <= o.value)) {
        o.value = std::isnan(phi) ? INFINITY : phi;
        o.time = t;
        o.state.resize(2 * n_);
        o.state << q, v;
      }
      return phi;
    };
    std::vector<double> phi(ticks.size());
    for (std::size_t k = 0; k < ticks.size(); ++k) phi[k] = consider(ticks[k].time, ticks[k].q, ticks[k].qdot);
    const double T = options.control_period;
    Eigen::VectorXd q, v;
    for (std::size_t k = 0; k + 1 < ticks.size(); ++k) {
      if (std::max(phi[k], phi[k + 1]) < tolerance_ - kSubtickBand) continue;
      for (int j = 1; j <= kSubtickPoints; ++j) {
        const double s = static_cast<double>(j) / (kSubtickPoints + 1);
        hermite(ticks[k].q, ticks[k].qdot, ticks[k + 1].q, ticks[k + 1].qdot, T, s, q, v);
        consider(ticks[k].time + s * T, q, v);
      }
    }
    o.passed = o.value <= tolerance_;
    if (!o.passed) {
      o.what = "the loop leaves the safe set: max phi = " + format_number(o.value, 4) + " m^2 > " +
               format_number(tolerance_) + " at t = " + format_number(o.time, 5) + " s" + worst_pair(o.state, worker);
    } else if (run.status != RunStatus::kCompleted) {
      o.passed = false, o.evaluated = false, o.what = "the run did not complete: " + run.message;
    }
    return o;
  }

 private:
  // ", <link> to <obstacle> at d = ... m" for the pair of largest phi at state [q; qdot].
  std::string worst_pair(const Eigen::VectorXd& x, InvarianceWorker& w) const {
    if (!x.allFinite()) return "";
    const controllers::SafeSet set = safe_.safe_set_at(x.head(n_), x.tail(n_), false, w.ws.get());
    const controllers::SafeSet::Pair* worst = nullptr;
    for (const controllers::SafeSet::Pair& p : set.pairs)
      if (!worst || p.phi > worst->phi) worst = &p;
    if (!worst) return "";
    return ", " + worst->link + " to " + worst->obstacle + " at d = " + format_number(worst->distance, 4) + " m";
  }

  const CertificationContext& c_;
  const controllers::SafeController& safe_;
  BoundarySet set_;
  int n_;
  double horizon_, tolerance_;
};

class SafetyInvarianceObligation final : public SampledObligation {
 public:
  const char* name() const override { return "safety_invariance"; }
  const char* summary() const override {
    return "runs of the real sampled-data loop from i.i.d. states of the SafeController's safe-set boundary layer "
           "(not carrying, no capsule inside an obstacle) keep the controller's max phi <= tolerance over the horizon, at the ticks and between "
           "them on the Hermite interpolant (a PAC bound for that distribution; the nominal scene)";
  }
  bool has_tolerance() const override { return true; }
  ObligationSettings defaults(const TaskSpec& task) const override {
    ObligationSettings s = SampledObligation::defaults(task);
    s.samples = 30;
    s.horizon = 1.0;
    s.tolerance = 0.0;
    return s;
  }

 protected:
  std::unique_ptr<SampledClaim> prepare(const CertificationContext& c, std::string& problem) const override {
    const controllers::SafeController* safe = safe_controller_of(c, problem);
    if (safe == nullptr) return nullptr;
    const ObligationSettings s = c.settings_of(*this);
    if (!(s.horizon > 0.0 && std::isfinite(s.horizon) && std::isfinite(s.tolerance))) {
      problem = "expected a positive horizon and a finite tolerance (m^2)";
      return nullptr;
    }
    if (c.nq != c.n_arm) {
      problem = "the task's plant has object joints; the SafeController's boundary states cover the arm only";
      return nullptr;
    }
    const std::unique_ptr<models::Plant> plant = safe->model().make_plant();
    const bool carries = geometry::SceneCollision(*plant).carries();
    return std::make_unique<InvarianceClaim>(c, *safe, *plant, carries, s.horizon, s.tolerance);
  }
};

}  // namespace

const ObligationProcedure& safety_invariance_obligation() {
  static const SafetyInvarianceObligation o;
  return o;
}

}  // namespace mcv::exec
