// impedance_passivity: the Cartesian impedance of a CartesianStiffnessController is well posed and stable as it
// is run, sampled at the control rate:
//   (1) its stiffness K and damping D (diagonal, world frame, rotation first) are symmetric positive definite;
//   (2) the sampled-data impedance is stable: the end effector's operational-space inertia Lambda (the task's
//       plant at its initial state), driven by the controller's wrench F_j = -K x_j - D v_j computed at each tick
//       and held over the period T (zero-order hold), has a one-period map Phi = A_d - B_d [K D] of spectral
//       radius below 1, with A_d, B_d the exact ZOH discretization of x'' = Lambda^-1 F. This is the bound the
//       continuous-time impedance does not show: a damping that is stable in continuous time is unstable once
//       d T / m exceeds 2 on an axis of small inertia (the wrist).
// Local (Lambda at the initial configuration) and for free motion: the loop with the environment's stiffness in
// it is plant_stability's. Deterministic: the checker recomputes it from the design and the task.

#include <Eigen/Eigenvalues>

#include "controllers/arm_controllers.h"
#include "core/format.h"
#include "exec/obligations/registry.h"
#include "verify/linearize.h"

namespace mcv::exec {
namespace {

class ImpedancePassivityObligation final : public ObligationProcedure {
 public:
  const char* name() const override { return "impedance_passivity"; }
  const char* summary() const override {
    return "the Cartesian stiffness and damping are symmetric positive definite and the sampled-data impedance "
           "(operational-space inertia at the initial state, zero-order hold at the control rate) is stable; "
           "local, free motion (the loop with the environment is plant_stability's)";
  }
  verify::Obligation discharge(CertificationContext& c) const override {
    const auto* cs = dynamic_cast<const controllers::CartesianStiffnessController*>(&c.design.system->tracking_controller());
    if (!cs)
      return inconclusive_obligation(name(), "the tracking controller is not a CartesianStiffnessController (" +
                                                 c.design.system->tracking_controller().info().name + ")");
    const controllers::CartesianStiffnessGains& g = cs->gains();
    verify::Obligation ob;
    ob.name = name();
    const Eigen::MatrixXd K = g.cartesian_stiffness.asDiagonal(), D = g.cartesian_damping.asDiagonal();
    const double k_min = g.cartesian_stiffness.minCoeff(), d_min = g.cartesian_damping.minCoeff();
    ob.evidence["stiffness_eigenvalues"] = vector_to_json(g.cartesian_stiffness);
    ob.evidence["damping_eigenvalues"] = vector_to_json(g.cartesian_damping);
    ob.evidence["symmetric"] = true;  // diagonal by construction
    ob.evidence["control_period"] = c.period;
    if (!(k_min > 0.0) || !(d_min > 0.0)) {
      ob.status = verify::ObligationStatus::kRefuted;
      ob.message = std::string("the ") + (k_min > 0.0 ? "damping" : "stiffness") +
                   " is not positive definite (smallest eigenvalue " + format_number(std::min(k_min > 0.0 ? d_min : k_min, 0.0)) + ")";
      return ob;
    }
    models::Plant plant(c.spec);
    c.task.apply_initial_state(plant);
    const Eigen::MatrixXd J = plant.ee_jacobian();
    const Eigen::MatrixXd G = J * plant.mass_matrix().llt().solve(J.transpose());  // Lambda^-1
    Eigen::MatrixXd Ac = Eigen::MatrixXd::Zero(12, 12), Bc = Eigen::MatrixXd::Zero(12, 6);
    Ac.topRightCorner(6, 6).setIdentity();
    Bc.bottomRows(6) = G;
    Eigen::MatrixXd Ad, Bd;
    verify::zoh_discretization(Ac, Bc, c.period, Ad, Bd);
    Eigen::MatrixXd KD(6, 12);
    KD << K, D;
    const Eigen::VectorXcd eig = (Ad - Bd * KD).eigenvalues();
    const double rho = eig.cwiseAbs().maxCoeff();
    // The axis-wise view that explains a failure: d_i T / m_i with m_i = 1 / G_ii (the inertia along axis i with
    // the others free), unstable beyond 2 for a damper alone.
    Eigen::VectorXd ratio(6);
    for (int i = 0; i < 6; ++i) ratio[i] = g.cartesian_damping[i] * c.period * G(i, i);
    ob.evidence["spectral_radius"] = rho;
    ob.evidence["damping_period_over_inertia"] = vector_to_json(ratio);
    ob.evidence["inertia_diagonal"] = vector_to_json(G.diagonal().cwiseInverse());
    if (!std::isfinite(rho)) {
      ob.status = verify::ObligationStatus::kInconclusive;
      ob.message = "the sampled impedance's spectral radius is not finite";
      return ob;
    }
    Eigen::Index worst = 0;
    ratio.maxCoeff(&worst);
    if (rho < 1.0) {
      ob.status = verify::ObligationStatus::kCertified;
      ob.message = "K and D positive definite; the sampled-data impedance at T = " + format_number(c.period) +
                   " s has spectral radius " + format_number(rho, 6) + " < 1 (largest d T / m = " +
                   format_number(ratio.maxCoeff(), 3) + " on axis " + std::to_string(worst) + ")";
    } else {
      ob.status = verify::ObligationStatus::kRefuted;
      ob.message = "the sampled-data impedance at T = " + format_number(c.period) + " s is unstable: spectral radius " +
                   format_number(rho, 6) + " >= 1 although K and D are positive definite (d T / m = " +
                   format_number(ratio[worst], 3) + " on axis " + std::to_string(worst) +
                   " of [rx, ry, rz, x, y, z]: over-damped for the sampling period)";
      verify::Counterexample ce;
      ce.initial_state = c.x_init;
      ce.value = rho;
      ce.what = "spectral radius of the sampled impedance's one-period map";
      ob.counterexample = ce;
    }
    return ob;
  }
};

}  // namespace

const ObligationProcedure& impedance_passivity_obligation() {
  static const ImpedancePassivityObligation o;
  return o;
}

}  // namespace mcv::exec
