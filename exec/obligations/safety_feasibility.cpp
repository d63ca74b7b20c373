// safety_feasibility: at arm states on and near the boundary of the safe set {phi <= 0} of a SafeController, the
// set it projects onto, {tau : phi_dot <= -eta for every active pair (phi >= -margin), the one-period rate for the
// pairs below that level, |tau_i| <= fraction * effort_i}, is non-empty. Decided exactly: CGAL's LP solver
// (geometry::solve_exact_qp, Gmpzf arithmetic) solves min s s.t. rows tau - s <= bounds, |tau| <= fraction * effort
// on the controller's own rows (SafeController::safe_set_at: the constraint data as the controller computes it in
// double precision, then exact); the set is non-empty exactly when s* <= 0, and s* (m^2/s) is the sample's value:
// the largest excess of a constraint over its bound at the best torque (negative: room to spare).
//
// The states: i.i.d. draws from the boundary layer B of the controller's safe set (safe_set_boundary.h), drawn from
// the certificate stream like every sampled claim (SampledClaim::sample_set). An infeasible state refutes, naming
// the tight pairs and the state. The tolerance setting is the fraction of the URDF effort limits (default 1: the
// robot's; a smaller one asks whether the set stays non-empty with less torque).

#include <algorithm>
#include <cmath>

#include "controllers/safe_controller.h"
#include "core/format.h"
#include "exec/obligations/registry.h"
#include "exec/obligations/safe_set_boundary.h"
#include "exec/sampled_obligation.h"
#include "geometry/exact_qp.h"

namespace mcv::exec {
namespace {

constexpr double kTightResidual = 1e-9;    // m^2/s: a row within this of s* at the optimum is tight (naming only)

struct FeasibilityWorker final : SampleWorker {
  std::unique_ptr<controllers::ControllerWorkspace> ws;
};

// min s s.t. rows tau - s <= bounds, |tau| <= limit, exactly: (tau*, s*).
geometry::ExactQpResult least_excess(const controllers::SafeSet& set, const Eigen::VectorXd& limit) {
  const auto m = set.rows.rows(), n = set.rows.cols();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m + 2 * n, n + 1);
  Eigen::VectorXd b(m + 2 * n);
  A.topLeftCorner(m, n) = set.rows;
  A.topRightCorner(m, 1).setConstant(-1.0);
  b.head(m) = set.bounds;
  A.block(m, 0, n, n).setIdentity();
  A.block(m + n, 0, n, n) = -Eigen::MatrixXd::Identity(n, n);
  b.segment(m, n) = limit;
  b.tail(n) = limit;
  Eigen::VectorXd c = Eigen::VectorXd::Zero(n + 1);
  c[n] = 1.0;
  return geometry::solve_exact_qp(Eigen::MatrixXd::Zero(n + 1, n + 1), c, A, b);
}

std::string state_text(const Eigen::VectorXd& x, int n) {
  auto list = [](const Eigen::VectorXd& v) {
    std::string s;
    for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? ", " : "") + format_number(v[i], 5);
    return "[" + s + "]";
  };
  return "q = " + list(x.head(n)) + " rad, qdot = " + list(x.segment(n, n)) + " rad/s" +
         (x[2 * n] > 0.5 ? ", carrying" : "");
}

class FeasibilityClaim final : public SampledClaim {
 public:
  FeasibilityClaim(const controllers::SafeController& c, const models::Plant& plant, bool carries, double fraction)
      : c_(c), set_(c, plant, carries, true), fraction_(fraction), n_(plant.n_arm()) {
    settings["initial_set"] = set_.to_json();
    settings["method"] = "the SafeController's constraint rows at each state, then CGAL's exact LP: min s s.t. "
                         "rows tau - s <= bounds, |tau_i| <= tolerance * effort_i; non-empty iff s* <= 0";
  }
  std::unique_ptr<SampleWorker> make_worker() const override {
    auto w = std::make_unique<FeasibilityWorker>();
    w->ws = c_.make_workspace();
    return w;
  }
  std::string claim_text() const override {
    return "at every sampled boundary state the safe control set within " + format_number(fraction_) +
           " x the effort limits is non-empty (exact LP)";
  }
  const verify::Set* sample_set() const override { return &set_; }
  std::string set_text() const override { return "the safe set's boundary states"; }

  SampleOutcome evaluate(SampleWorker& w, const Eigen::VectorXd& x) const override {
    if (!x.allFinite()) return undrawn_boundary_state();
    SampleOutcome o;
    const bool carrying = x[2 * n_] > 0.5;
    const controllers::SafeSet set =
        c_.safe_set_at(x.head(n_), x.segment(n_, n_), carrying, static_cast<FeasibilityWorker&>(w).ws.get());
    o.state = x;
    if (set.rows.rows() == 0) {  // not on the boundary after all (cannot happen for a state of B)
      o.value = -INFINITY;
      o.passed = true;
      return o;
    }
    const geometry::ExactQpResult r = least_excess(set, fraction_ * set.effort);
    if (!r.feasible || r.unbounded) {  // the box makes it feasible and bounded: an exact-solver problem
      o.evaluated = false;
      o.what = "the exact LP reported it infeasible or unbounded";
      return o;
    }
    o.value = r.x[n_];
    o.passed = o.value <= 0.0;
    if (!o.passed) o.what = "the safe control set is empty at " + state_text(x, n_) + ": " + tight_pairs(set, r.x);
    return o;
  }

 private:
  // The pairs whose rows are tight at the exact optimum: the ones no torque within the limits can satisfy together.
  std::string tight_pairs(const controllers::SafeSet& set, const Eigen::VectorXd& opt) const {
    std::string s;
    const Eigen::VectorXd excess = set.rows * opt.head(n_) - set.bounds;
    for (Eigen::Index i = 0; i < excess.size(); ++i) {
      if (excess[i] < opt[n_] - kTightResidual) continue;
      const controllers::SafeSet::Pair& p = set.pairs[static_cast<std::size_t>(i)];
      s += (s.empty() ? "" : "; ") + p.link + " to " + p.obstacle + " (d = " + format_number(p.distance, 4) +
           " m, phi = " + format_number(p.phi, 4) + " m^2" + (p.active ? ", active" : "") + ")";
    }
    return "the best torque within " + format_number(fraction_) + " x the effort limits leaves phi_dot " +
           format_number(opt[n_], 4) + " m^2/s above its bound for " + s;
  }

  const controllers::SafeController& c_;
  BoundarySet set_;
  double fraction_;
  int n_;
};

class SafetyFeasibilityObligation final : public SampledObligation {
 public:
  const char* name() const override { return "safety_feasibility"; }
  const char* summary() const override {
    return "at i.i.d. states drawn uniformly from the SafeController's safe-set boundary layer (-margin <= max phi "
           "<= 0, no capsule inside an obstacle, joints within their limits, rates within half their limits) its constraint set is non-empty "
           "within the effort limits, decided exactly by CGAL's LP solver on the controller's constraint data (a "
           "PAC bound for that distribution; the nominal scene)";
  }
  bool has_tolerance() const override { return true; }
  bool has_horizon() const override { return false; }
  ObligationSettings defaults(const TaskSpec& task) const override {
    ObligationSettings s = SampledObligation::defaults(task);
    s.tolerance = 1.0;
    return s;
  }

 protected:
  std::unique_ptr<SampledClaim> prepare(const CertificationContext& c, std::string& problem) const override {
    const controllers::SafeController* safe = safe_controller_of(c, problem);
    if (safe == nullptr) return nullptr;
    const double fraction = c.settings_of(*this).tolerance;
    if (!(fraction > 0.0 && std::isfinite(fraction))) {
      problem = "the tolerance (fraction of the effort limits) must be positive, found " + format_number(fraction);
      return nullptr;
    }
    const std::unique_ptr<models::Plant> plant = safe->model().make_plant();
    const bool carries = geometry::SceneCollision(*plant).carries();
    return std::make_unique<FeasibilityClaim>(*safe, *plant, carries, fraction);
  }
};

}  // namespace

const ObligationProcedure& safety_feasibility_obligation() {
  static const SafetyFeasibilityObligation o;
  return o;
}

}  // namespace mcv::exec
