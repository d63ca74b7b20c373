// plant_stability: the real sampled-data closed loop (Simbody plant, converters, both controllers, zero-order
// hold at the control rate) is stable at its equilibrium: the one-period map's spectral radius below 1, or
// semistable along the manifold of equilibria of a redundant arm (verify/semistability.h). The checker finds the
// equilibrium and linearizes the loop itself.

#include "exec/obligations/registry.h"
#include "core/error.h"
#include "verify/linearize.h"
#include "verify/semistability.h"

namespace mcv::exec {
namespace {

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
    verify::Obligation ob = verify::check_plant_semistability(*c.sampled, c.x_eq, verify::SemistabilityOptions{});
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
