#pragma once
// The registered obligations (one file each in this folder) and what several of them share.

#include "controllers/linear_controllers.h"
#include "exec/obligation.h"

namespace mcv::exec {

const ObligationProcedure& interface_obligation();
const ObligationProcedure& riccati_obligation();
const ObligationProcedure& model_stability_obligation();
const ObligationProcedure& plant_stability_obligation();
const ObligationProcedure& model_fidelity_obligation();
const ObligationProcedure& task_convergence_obligation();
const ObligationProcedure& task_success_obligation();
const ObligationProcedure& actuator_limits_obligation();
const ObligationProcedure& impedance_passivity_obligation();
const ObligationProcedure& collision_free_obligation();
const ObligationProcedure& safety_feasibility_obligation();
const ObligationProcedure& safety_invariance_obligation();

// The LQR design problem of the design's task controller as the controller solved it: its model (ZOH-discretized
// when it is a discrete design), Q, R and its own Riccati solution. Null lqr when the task controller is not an
// LQRController.
struct LqrProblem {
  const controllers::LqrController* lqr = nullptr;
  verify::RiccatiKind kind = verify::RiccatiKind::kContinuous;
  Eigen::MatrixXd A, B;
};
LqrProblem lqr_problem(const CertificationContext& context);

// An inconclusive outcome of obligation `name` with the reason.
verify::Obligation inconclusive_obligation(const std::string& name, const std::string& why);

}  // namespace mcv::exec
