#pragma once
// Stability of an equilibrium modulo a manifold of equilibria (semistability), for redundant arms.

#include <Eigen/Dense>

#include "verify/closed_loop.h"
#include "verify/linearize.h"
#include "verify/obligations.h"

namespace mcv::verify {

// --- plant_stability modulo a manifold of equilibria (redundant arms) -----------------------------------------
// A redundant arm whose tracking controller holds the end effector (6 axes) and only damps the null-space motion
// (PoseForceController: null-space damping, no null-space stiffness) has a manifold of equilibria through x_eq:
// every self-motion configuration at rest with the task at its set point. The one-period map then has the
// eigenvalue 1 (continuous: 0) along its tangent, and asymptotic stability of the isolated point x_eq is
// impossible: check_plant_stability refutes it. The property that holds and matters is semistability:
// every trajectory starting near x_eq converges to an equilibrium near x_eq. It holds (center-manifold theorem
// for a manifold of equilibria, e.g. Bhat & Bernstein 2003) when
//   (1) the eigenvalues of Phi with |lambda - 1| <= neutral_tol (continuous A_cl: |lambda| <= neutral_tol / T)
//       are d real eigenvalues whose eigenvectors are linearly independent (1 semisimple),
//   (2) each of them is tangent to the set of equilibria: find_equilibrium started at x_eq + h v converges to an
//       equilibrium x* whose offset along v is at least h / 2 (an equilibrium other than x_eq in that direction),
//   (3) every other eigenvalue has |lambda| < 1 - margin (and, for sampled-data loops, the continuous ones
//       Re lambda < -margin), the transversal spectrum.
// Returns the check_plant_stability obligation unchanged when it is certified or inconclusive, or when
// its refutation is not explained by such neutral modes (then the counterexample is verify's). Otherwise the
// obligation is certified with the message "semistable: ..." and evidence "strict" (verify's status and message),
// "neutral_modes" [{eigenvalue, direction, equilibrium, offset, residual}], "transversal_spectral_radius" (and
// "transversal_spectral_abscissa" for sampled-data loops). Condition (2) failing for a neutral mode gives
// inconclusive (the reason names the mode). Throws what check_plant_stability throws.
struct SemistabilityOptions {
  PlantStabilityOptions stability;  // margin applies to the transversal spectrum
  double neutral_tol = 1e-6;                // |lambda - 1| of a neutral eigenvalue of Phi
  double tangent_step = 1e-4;               // h, relative to max(1, ||x_eq||_inf)
  EquilibriumOptions equilibrium{1e-9, 50, 30};
};
Obligation check_plant_semistability(const ClosedLoop& loop, const Eigen::VectorXd& x_eq,
                                            const SemistabilityOptions& options = {});

}  // namespace mcv::verify
