#pragma once
// Linear-quadratic regulators on top of the Riccati solvers (verify/riccati.h), and zero-order-hold
// discretization.
//
// Continuous: minimize int_0^inf x'Qx + 2x'Nu + u'Ru dt subject to x' = Ax + Bu.
// Discrete:   minimize sum_k x'Qx + 2x'Nu + u'Ru subject to x+ = Ax + Bu.
// Sizes: A n x n, B n x m, Q n x n symmetric, R m x m symmetric (positive definite for the continuous case),
// N n x m or empty. The optimal feedback is u = -K x with K m x n, and S (n x n) is the stabilizing Riccati
// solution: the optimal cost from x0 is x0' S x0.

#include <Eigen/Dense>

#include "verify/riccati.h"

namespace mcv::verify {

struct LqrResult {
  Eigen::MatrixXd K;                         // m x n, u = -K x
  Eigen::MatrixXd S;                         // n x n, the stabilizing Riccati solution
  Eigen::VectorXcd closed_loop_eigenvalues;  // eig(A - B K)
  RiccatiResult riccati;                     // the full solver report (residuals, rcond, status)
};

// Throws mcv::InputError for malformed arguments (as solve_care) and mcv::NumericalError carrying the Riccati
// message when no stabilizing solution was computed (e.g. "lqr_continuous: not stabilizable: ...").
LqrResult lqr_continuous(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B,
                         const Eigen::Ref<const Eigen::MatrixXd>& Q, const Eigen::Ref<const Eigen::MatrixXd>& R,
                         const Eigen::Ref<const Eigen::MatrixXd>& N = Eigen::MatrixXd(),
                         const RiccatiOptions& options = {});
// As lqr_continuous for the discrete-time problem (solve_dare; R may be singular when R + B'SB is invertible).
LqrResult lqr_discrete(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B,
                       const Eigen::Ref<const Eigen::MatrixXd>& Q, const Eigen::Ref<const Eigen::MatrixXd>& R,
                       const Eigen::Ref<const Eigen::MatrixXd>& N = Eigen::MatrixXd(),
                       const RiccatiOptions& options = {});

// Zero-order-hold discretization of x' = Ax + Bu with period dt > 0:
// Ad = exp(A dt), Bd = int_0^dt exp(A s) ds B, both read off exp([A B; 0 0] dt) (Pade scaling and squaring).
// Throws mcv::InputError for non-square A, mismatched B, non-finite entries or dt <= 0.
struct ZohDiscretization {
  Eigen::MatrixXd Ad;  // n x n
  Eigen::MatrixXd Bd;  // n x m
};
ZohDiscretization discretize_zoh(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                 const Eigen::Ref<const Eigen::MatrixXd>& B, double dt);

}  // namespace mcv::verify
