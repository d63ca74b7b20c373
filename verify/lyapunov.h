#pragma once
// Lyapunov, Stein and Sylvester equations by the Bartels-Stewart method on real Schur forms (LAPACK dgees, then
// dtrsyl for the continuous triangular equations and a quasi-triangular back substitution for the Stein one).
//
// All inputs are dense double matrices; arguments are validated (square, matching sizes, finite entries) and bad
// ones throw mcv::InputError naming the argument. An equation that is singular or too close to singular (common
// eigenvalues, as defined per function) throws mcv::NumericalError.

#include <Eigen/Dense>

namespace mcv::verify {

// Solves A X + X A' + Q = 0 for X (n x n). A n x n, Q n x n (X is symmetric when Q is; the result is then
// symmetrized). Unique iff lambda_i(A) + lambda_j(A) != 0 for all i, j; throws NumericalError when LAPACK
// reports the equation as (nearly) singular.
Eigen::MatrixXd solve_continuous_lyapunov(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                          const Eigen::Ref<const Eigen::MatrixXd>& Q);

// Solves A X A' - X + Q = 0 (the Stein equation) for X (n x n). A n x n, Q n x n (symmetric Q gives symmetric X).
// Unique iff lambda_i(A) lambda_j(A) != 1 for all i, j; throws NumericalError when a diagonal block system is
// singular to working precision.
Eigen::MatrixXd solve_discrete_lyapunov(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                        const Eigen::Ref<const Eigen::MatrixXd>& Q);

// The triangular kernels of the two solvers above, for callers that already hold a real Schur form T (upper
// quasi-triangular, a 2 x 2 diagonal block wherever the subdiagonal is non-zero, as dgees returns it). Not
// validated beyond debug assertions; the same NumericalError on (nearly) singular equations.
// Solves T' Y + Y T = C (T n x n, C n x n).
Eigen::MatrixXd solve_transposed_lyapunov_schur(const Eigen::MatrixXd& T, const Eigen::MatrixXd& C);
// Solves T Y T' - Y = F (T n x n, F n x n).
Eigen::MatrixXd solve_stein_schur(const Eigen::MatrixXd& T, const Eigen::MatrixXd& F);

// Solves A X + X B = C for X (n x m). A n x n, B m x m, C n x m. Unique iff lambda_i(A) + lambda_j(B) != 0;
// throws NumericalError when LAPACK reports the equation as (nearly) singular.
Eigen::MatrixXd solve_sylvester(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B,
                                const Eigen::Ref<const Eigen::MatrixXd>& C);

}  // namespace mcv::verify
