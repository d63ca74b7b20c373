// The obligation registry: certification order. Adding an obligation: one file in this folder and one line here.

#include "exec/obligations/registry.h"

namespace mcv::exec {

const std::vector<const ObligationProcedure*>& obligation_registry() {
  static const std::vector<const ObligationProcedure*> registry = {
      &interface_obligation(),       &riccati_obligation(),         &model_stability_obligation(),
      &plant_stability_obligation(), &impedance_passivity_obligation(),
      &model_fidelity_obligation(), &task_convergence_obligation(),
      &task_success_obligation(),   &actuator_limits_obligation(), &collision_free_obligation(),
      &safety_feasibility_obligation(), &safety_invariance_obligation()};
  return registry;
}

}  // namespace mcv::exec
