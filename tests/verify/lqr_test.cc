// LQR on top of the Riccati solvers, and zero-order-hold discretization.

#include "verify/lqr.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"

namespace mcv::verify {
namespace {

using Eigen::MatrixXd;

TEST(Lqr, ContinuousDoubleIntegrator) {
  const MatrixXd A = (MatrixXd(2, 2) << 0, 1, 0, 0).finished();
  const MatrixXd B = (MatrixXd(2, 1) << 0, 1).finished();
  const LqrResult r = lqr_continuous(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
  EXPECT_NEAR(r.K(0, 0), 1.0, 1e-13);
  EXPECT_NEAR(r.K(0, 1), std::sqrt(3.0), 1e-13);
  // Closed loop s^2 + sqrt(3) s + 1: eigenvalues (-sqrt(3) +- i) / 2.
  for (auto l : r.closed_loop_eigenvalues) {
    EXPECT_NEAR(l.real(), -std::sqrt(3.0) / 2, 1e-13);
    EXPECT_NEAR(std::abs(l.imag()), 0.5, 1e-13);
  }
  EXPECT_EQ(r.riccati.status, RiccatiStatus::kSolved);
  EXPECT_EQ(r.S, r.riccati.X);
}

TEST(Lqr, CartPoleBalanceModel) {
  // The balance task's linear model (tasks/examples/cartpole_care.json): cart 0.1 kg, pole 0.01 kg at 0.25 m.
  const double M = 0.1, m = 0.01, l = 0.25, g = 9.81;
  MatrixXd A = MatrixXd::Zero(4, 4), B = MatrixXd::Zero(4, 1);
  A(0, 2) = A(1, 3) = 1;
  A(2, 1) = m * g / M;
  A(3, 1) = (M + m) * g / (M * l);
  B(2, 0) = 1 / M;
  B(3, 0) = 1 / (M * l);
  const MatrixXd Q = Eigen::Vector4d(1, 10, 0.1, 0.1).asDiagonal();
  const LqrResult r = lqr_continuous(A, B, Q, MatrixXd::Constant(1, 1, 0.1));
  EXPECT_LT(r.closed_loop_eigenvalues.real().maxCoeff(), -0.5);  // well damped, not marginal
  EXPECT_LE(r.riccati.residual_rel, 1e-12);
  // Discrete design at the 1 kHz control rate of the same plant.
  const ZohDiscretization d = discretize_zoh(A, B, 1e-3);
  const LqrResult rd = lqr_discrete(d.Ad, d.Bd, Q * 1e-3, MatrixXd::Constant(1, 1, 0.1 * 1e-3));
  EXPECT_LT(rd.closed_loop_eigenvalues.cwiseAbs().maxCoeff(), 1.0);
  // The sampled-data gain approaches the continuous one as dt -> 0 (first order in dt).
  EXPECT_LE((rd.K - r.K).norm(), 0.05 * r.K.norm());
}

TEST(Lqr, ThrowsWithTheRiccatiReason) {
  const MatrixXd A = (MatrixXd(2, 2) << 1, 0, 0, -1).finished();
  const MatrixXd B = (MatrixXd(2, 1) << 0, 1).finished();
  try {
    lqr_continuous(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
    FAIL();
  } catch (const NumericalError& e) {
    EXPECT_STREQ(e.what(),
                 "lqr_continuous: no_stabilizing_solution: not stabilizable: (A, B) has the uncontrollable "
                 "eigenvalue 1 with Re >= 0");
  }
  EXPECT_THROW(lqr_discrete(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(2, 2)), InputError);
}

TEST(Zoh, MatchesClosedFormsAndSeries) {
  // Double integrator: Ad = [1 dt; 0 1], Bd = [dt^2 / 2; dt].
  const MatrixXd A = (MatrixXd(2, 2) << 0, 1, 0, 0).finished();
  const MatrixXd B = (MatrixXd(2, 1) << 0, 1).finished();
  const double dt = 0.1;
  const ZohDiscretization d = discretize_zoh(A, B, dt);
  EXPECT_LE((d.Ad - (MatrixXd(2, 2) << 1, dt, 0, 1).finished()).norm(), 1e-15);
  EXPECT_LE((d.Bd - (MatrixXd(2, 1) << dt * dt / 2, dt).finished()).norm(), 1e-15);
  // Scalar a = -2: Ad = e^{-2 dt}, Bd = (1 - e^{-2 dt}) / 2 * b.
  const ZohDiscretization s = discretize_zoh(MatrixXd::Constant(1, 1, -2), MatrixXd::Constant(1, 1, 3), dt);
  EXPECT_NEAR(s.Ad(0, 0), std::exp(-0.2), 1e-15);
  EXPECT_NEAR(s.Bd(0, 0), 3 * (1 - std::exp(-0.2)) / 2, 1e-15);
  EXPECT_THROW(discretize_zoh(A, B, 0.0), InputError);
  EXPECT_THROW(discretize_zoh(A, MatrixXd::Ones(3, 1), dt), InputError);
}

}  // namespace
}  // namespace mcv::verify
