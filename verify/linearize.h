#pragma once
// Linearization of closed loops by central differences, the one-period map of sampled-data loops, and an
// equilibrium finder.
//
// Central differences with per-coordinate steps scaled to the state: h_i = eps^(1/3) * max(1, |x_i|)
// (eps = 2.2e-16, so h ~ 6e-6 for unit states), which balances the O(h^2) truncation error against the
// O(eps / h) rounding error; for a function linear in x the result is exact up to rounding (~1e-10 relative).

#include <Eigen/Dense>
#include <functional>
#include <string>

#include "verify/closed_loop.h"
#include "verify/ensemble.h"

namespace mcv::verify {

// J (rows x x.size()) = d f / d x at x, central differences with the steps above; f writes `rows` values.
// f is called 2 * x.size() times. Throws NumericalError when f returns non-finite values.
Eigen::MatrixXd central_difference_jacobian(const std::function<void(const double* x, double* y)>& f, int rows,
                                            const Eigen::Ref<const Eigen::VectorXd>& x);

// The central-difference step of coordinate value xi.
double central_difference_step(double xi);

// Continuous loop: A = dF/dx at (t, x) (n x n); F0 = F(t, x).
struct ContinuousLinearization {
  Eigen::MatrixXd A;
  Eigen::VectorXd F0;
};
ContinuousLinearization linearize_continuous(ClosedLoop& loop, const Eigen::Ref<const Eigen::VectorXd>& x,
                                             double t = 0.0);

// Sampled-data loop at (x*, u* = k(x*)): A_c = df/dx (n x n), B_c = df/du (n x m), K_x = dk/dx (m x n) by
// central differences, the exact zero-order-hold discretization A_d = e^{A_c T}, B_d = int_0^T e^{A_c s} ds B_c
// (one matrix exponential of [[A_c, B_c], [0, 0]] T), and the one-period closed-loop map Jacobian
// Phi = A_d + B_d K_x, which is the Jacobian of the sampled-data map at an equilibrium (f(x*, u*) = 0: the
// variational equation along a constant trajectory has constant coefficients). Also A_cl = A_c + B_c K_x, the
// loop with the controller applied continuously. f0 = f(x*, u*).
struct SampledDataLinearization {
  Eigen::MatrixXd A_c, B_c, K_x, A_d, B_d, Phi, A_cl;
  Eigen::VectorXd u0, f0;
  double T = 0.0;
};
SampledDataLinearization linearize_sampled_data(ClosedLoop& loop, const Eigen::Ref<const Eigen::VectorXd>& x,
                                                double t = 0.0);

// Zero-order-hold discretization (A_d, B_d) of x' = A x + B u over T (matrix exponential of the augmented
// matrix, Eigen's scaling-and-squaring Pade).
void zoh_discretization(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B,
                        double T, Eigen::MatrixXd& A_d, Eigen::MatrixXd& B_d);

// The one-period map x -> Phi(x) of a sampled-data loop (integrated with CVODE at the given options) or the
// next-state map of a discrete loop, and its Jacobian by central differences through the integration (valid
// away from equilibria; accuracy ~ integration error / h, so use tight tolerances, e.g. rtol 1e-12).
// Throws NumericalError when the integration fails.
Eigen::VectorXd period_map(ClosedLoop& loop, const Eigen::Ref<const Eigen::VectorXd>& x, double t,
                           const IntegratorOptions& options);
Eigen::MatrixXd period_map_jacobian(ClosedLoop& loop, const Eigen::Ref<const Eigen::VectorXd>& x, double t,
                                    const IntegratorOptions& options);

// The matrix that decides local stability of the loop at x: A (continuous, stable iff Hurwitz) or the one-period
// map Jacobian Phi (sampled-data: via the exact ZOH formula; discrete: central differences of the step map;
// stable iff Schur).
Eigen::MatrixXd local_stability_matrix(ClosedLoop& loop, const Eigen::Ref<const Eigen::VectorXd>& x, double t = 0.0);

// Damped Newton on the equilibrium residual r(x): F(x) (continuous), f(x, k(x)) (sampled-data), Phi(x) - x
// (discrete), with the central-difference Jacobian (least squares when singular) and backtracking on ||r||.
enum class EquilibriumStatus { kConverged, kNotConverged, kSingular };
const char* to_string(EquilibriumStatus s);  // "converged", "not_converged", "singular"
struct EquilibriumOptions {
  double tol = 1e-10;      // on ||r||_inf
  int max_iterations = 50;
  int max_backtracks = 30;
};
struct EquilibriumResult {
  EquilibriumStatus status = EquilibriumStatus::kNotConverged;
  Eigen::VectorXd x;
  double residual = NAN;  // ||r(x)||_inf
  int iterations = 0;
  std::string message;
};
EquilibriumResult find_equilibrium(ClosedLoop& loop, const Eigen::Ref<const Eigen::VectorXd>& x0,
                                   const EquilibriumOptions& options = {}, double t = 0.0);

}  // namespace mcv::verify
