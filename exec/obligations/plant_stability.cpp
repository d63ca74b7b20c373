// plant_stability: the real sampled-data closed loop (Simbody plant, converters, both controllers, zero-order
// hold at the control rate) is stable at its equilibrium: the one-period map's spectral radius below 1, or
// semistable along the manifold of equilibria of a redundant arm (verify/semistability.h). The checker finds the
// equilibrium and linearizes the loop itself.

#include <cmath>

#include "core/error.h"
#include "core/format.h"
#include "exec/obligations/registry.h"
#include "verify/linearize.h"
#include "verify/semistability.h"

namespace mcv::exec {
namespace {

// How the control system depends on time at the equilibrium state (a task controller such as
// CartesianInterpolationController reads the measured time), from its torques at x_eq at every control tick of
// the task's duration: "" when they are the same at every tick (a time-invariant loop over the task); a note when
// the reference holds over the first control period and moves later (the claim is the loop's at the equilibrium
// before the reference moves, which is what the one-period map at t = 0 is); "moves ..." when it moves within the
// first period (no equilibrium of the time-varying loop: the obligation does not apply).
std::string moving_reference(CertificationContext& c) {
  const int m = c.sampled->input_dimension();
  Eigen::VectorXd u0(m), u(m);
  c.sampled->control(0.0, c.x_eq.data(), u0.data());
  const double scale = 1e-12 * (1.0 + u0.cwiseAbs().maxCoeff());
  const long ticks = std::lround(c.task.duration / c.period);
  for (long k = 1; k <= ticks; ++k) {
    const double t = static_cast<double>(k) * c.period;
    c.sampled->control(t, c.x_eq.data(), u.data());
    if ((u - u0).cwiseAbs().maxCoeff() <= scale) continue;
    if (k == 1)
      return "moves within the first control period (the torques at the equilibrium state change from t = 0 to "
             "t = T): a moving reference has no equilibrium, and plant_stability does not apply to it";
    return "time-varying loop: the reference holds over the first control period and moves from t = " +
           format_number(t) + " s on; this is the stability of the loop at its equilibrium before the reference "
           "moves (t = 0), not along the moving reference (not covered)";
  }
  return "";
}

class PlantStabilityObligation final : public ObligationProcedure {
 public:
  const char* name() const override { return "plant_stability"; }
  const char* summary() const override {
    return "the linearization of the real sampled-data plant loop at its equilibrium is stable (spectral radius "
           "of the one-period map below 1) or semistable along a manifold of equilibria; local only";
  }
  verify::Obligation discharge(CertificationContext& c) const override {
    if (!c.sampled) return inconclusive_obligation(name(), "no plant closed loop: " + c.loop_problem);
    if (!c.equilibrium_problem.empty()) return inconclusive_obligation(name(), c.equilibrium_problem);
    const std::string moving = moving_reference(c);
    if (!moving.empty() && moving.rfind("moves", 0) == 0) return inconclusive_obligation(name(), moving);
    verify::Obligation ob = verify::check_plant_semistability(*c.sampled, c.x_eq, verify::SemistabilityOptions{});
    if (!moving.empty()) {
      ob.evidence["reference"] = moving;
      ob.message += "; " + moving;
    }
    try {
      c.plant_eigenvalues = verify::linearize_sampled_data(*c.sampled, c.x_eq).Phi.eigenvalues();
    } catch (const Error&) {
      // the obligation above reports the failure
    }
    return ob;
  }
};

}  // namespace

const ObligationProcedure& plant_stability_obligation() {
  static const PlantStabilityObligation o;
  return o;
}

}  // namespace mcv::exec
