// Lyapunov, Stein and Sylvester solvers: residuals on random equations with real and complex spectra, known
// solutions, and the singular cases.

#include "verify/lyapunov.h"

#include <gtest/gtest.h>

#include <random>
#include <string>

#include "tests/verify/random_matrices.h"
#include "core/error.h"
#include "core/rng.h"

namespace mcv::verify {
namespace {

using Eigen::MatrixXd;

// Backward-stable Bartels-Stewart: residual ~ n eps ||A|| ||X||; 1e-12 relative leaves margin at n <= 40 for
// the separations used here (eigenvalues kept away from the singular sets).
constexpr double kResidualTol = 1e-12;

using test_util::randn;

// Random matrix with spectral abscissa shifted to `abscissa` (complex pairs generic).
MatrixXd shifted(Rng& rng, int n, double abscissa) {
  MatrixXd A = randn(rng, n, n) / std::sqrt(static_cast<double>(n));
  const double a = A.eigenvalues().real().maxCoeff();
  A.diagonal().array() += abscissa - a;
  return A;
}

TEST(Lyapunov, ContinuousRandomResidualAndSymmetry) {
  for (int n : {1, 2, 5, 17, 40}) {
    Rng rng = sample_stream(11, n);
    const MatrixXd A = shifted(rng, n, -0.5);
    const MatrixXd L = randn(rng, n, n);
    const MatrixXd Q = L * L.transpose();
    const MatrixXd X = solve_continuous_lyapunov(A, Q);
    const double res = (A * X + X * A.transpose() + Q).norm();
    EXPECT_LE(res, kResidualTol * (2 * A.norm() * X.norm() + Q.norm())) << "n=" << n;
    EXPECT_EQ((X - X.transpose()).norm(), 0.0);
    // A Hurwitz and Q >= 0: X is the controllability Gramian, positive semidefinite.
    EXPECT_GE(Eigen::SelfAdjointEigenSolver<MatrixXd>(X).eigenvalues()(0), -1e-12 * X.norm());
  }
}

// The triangular kernels on a real Schur form T (from the Schur decomposition of a random matrix with complex
// pairs), including the eigenvalues |mu| > 1 the DARE refinement feeds to the Stein kernel.
TEST(Lyapunov, SchurKernelsOnQuasiTriangularForms) {
  for (int n : {1, 2, 7, 24}) {
    Rng rng = sample_stream(14, n);
    const MatrixXd C = randn(rng, n, n);
    const MatrixXd Tc = Eigen::RealSchur<MatrixXd>(shifted(rng, n, -0.5), false).matrixT();
    const MatrixXd Y = solve_transposed_lyapunov_schur(Tc, C);
    EXPECT_LE((Tc.transpose() * Y + Y * Tc - C).norm(), kResidualTol * (2 * Tc.norm() * Y.norm() + C.norm()))
        << "n=" << n;
    MatrixXd A = randn(rng, n, n);
    A *= 1.5 / A.eigenvalues().cwiseAbs().minCoeff();  // every |mu| >= 1.5: T Y T' - Y is far from singular
    const MatrixXd Td = Eigen::RealSchur<MatrixXd>(A, false).matrixT();
    const MatrixXd Z = solve_stein_schur(Td, C);
    EXPECT_LE((Td * Z * Td.transpose() - Z - C).norm(),
              kResidualTol * (Td.norm() * Td.norm() * Z.norm() + Z.norm() + C.norm()))
        << "n=" << n;
  }
}

TEST(Lyapunov, DiscreteRandomResidualWithComplexBlocks) {
  for (int n : {1, 2, 3, 6, 19, 40}) {
    Rng rng = sample_stream(12, n);
    MatrixXd A = randn(rng, n, n);
    A *= 0.9 / A.eigenvalues().cwiseAbs().maxCoeff();  // spectral radius 0.9, generic complex pairs
    const MatrixXd Q = randn(rng, n, n);
    const MatrixXd Qs = Q + Q.transpose();
    const MatrixXd X = solve_discrete_lyapunov(A, Qs);
    const double res = (A * X * A.transpose() - X + Qs).norm();
    EXPECT_LE(res, kResidualTol * (A.norm() * A.norm() * X.norm() + X.norm() + Qs.norm())) << "n=" << n;
    // Non-symmetric right-hand side: no symmetrization, still solved.
    const MatrixXd Y = solve_discrete_lyapunov(A, Q);
    EXPECT_LE((A * Y * A.transpose() - Y + Q).norm(),
              kResidualTol * (A.norm() * A.norm() * Y.norm() + Y.norm() + Q.norm()));
  }
}

TEST(Lyapunov, DiscreteAgainstSeries) {
  // For rho(A) < 1, X = sum_k A^k Q A'^k: an independent computation.
  const MatrixXd A = (MatrixXd(3, 3) << 0.5, 0.3, 0, -0.3, 0.5, 0.1, 0, 0, -0.2).finished();
  const MatrixXd Q = MatrixXd::Identity(3, 3);
  MatrixXd S = MatrixXd::Zero(3, 3), P = Q;
  for (int k = 0; k < 200; ++k) {
    S += P;
    P = A * P * A.transpose();
  }
  EXPECT_LE((solve_discrete_lyapunov(A, Q) - S).norm(), 1e-14 * S.norm());
}

TEST(Lyapunov, ScalarClosedForms) {
  EXPECT_DOUBLE_EQ(solve_continuous_lyapunov(MatrixXd::Constant(1, 1, -2), MatrixXd::Constant(1, 1, 8))(0, 0), 2.0);
  EXPECT_NEAR(solve_discrete_lyapunov(MatrixXd::Constant(1, 1, 0.5), MatrixXd::Constant(1, 1, 3))(0, 0), 4.0, 1e-15);
}

TEST(Sylvester, RandomResidual) {
  for (int n : {1, 3, 12}) {
    for (int m : {1, 4, 9}) {
      Rng rng = sample_stream(13, n * 100 + m);
      const MatrixXd A = shifted(rng, n, 2.0), B = shifted(rng, m, -1.0) + MatrixXd::Identity(m, m) * 4.0;
      const MatrixXd C = randn(rng, n, m);
      const MatrixXd X = solve_sylvester(A, B, C);
      EXPECT_LE((A * X + X * B - C).norm(), kResidualTol * ((A.norm() + B.norm()) * X.norm() + C.norm()));
    }
  }
}

TEST(Lyapunov, SingularEquationsThrow) {
  // lambda = +-i: lambda_1 + lambda_2 = 0 (continuous), lambda^2 = 1 for lambda = 1 (discrete).
  const MatrixXd Rot = (MatrixXd(2, 2) << 0, 1, -1, 0).finished();
  EXPECT_THROW(solve_continuous_lyapunov(Rot, MatrixXd::Identity(2, 2)), NumericalError);
  EXPECT_THROW(solve_discrete_lyapunov(MatrixXd::Identity(2, 2), MatrixXd::Identity(2, 2)), NumericalError);
  EXPECT_THROW(solve_sylvester(MatrixXd::Identity(1, 1), -MatrixXd::Identity(1, 1), MatrixXd::Ones(1, 1)),
               NumericalError);
}

TEST(Lyapunov, BadArgumentsNameTheArgument) {
  try {
    solve_continuous_lyapunov(MatrixXd::Identity(2, 2), MatrixXd::Identity(3, 3));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "Q: expected 2 x 2 (the size of A), found 3 x 3");
  }
  try {
    solve_sylvester(MatrixXd::Identity(2, 2), MatrixXd::Identity(3, 3), MatrixXd::Ones(3, 2));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "C: expected 2 x 3 (rows of A by columns of B), found 3 x 2");
  }
  MatrixXd A = MatrixXd::Identity(2, 2);
  A(0, 1) = INFINITY;
  EXPECT_THROW(solve_discrete_lyapunov(A, MatrixXd::Identity(2, 2)), InputError);
}

}  // namespace
}  // namespace mcv::verify
