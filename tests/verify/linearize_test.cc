#include "verify/linearize.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/rng.h"

namespace mcv::verify {
namespace {

// Central differences of a linear map are exact up to rounding: eps * |F| / h ~ 1e-10 relative.
constexpr double kLinearExactTol = 1e-8;
// Pendulum: truncation h^2 |F'''| / 6 ~ 4e-11 * g/l plus rounding ~1e-10.
constexpr double kSmoothTol = 1e-8;

TEST(Linearize, CentralDifferenceStepIsScaledToTheState) {
  const double h1 = central_difference_step(0.0), h2 = central_difference_step(100.0);
  EXPECT_NEAR(h1, std::cbrt(2.220446049250313e-16), 1e-20);
  EXPECT_NEAR(h2, 100.0 * h1, 1e-18);
}

TEST(Linearize, LinearContinuousLoopIsExact) {
  Rng rng(7);
  std::normal_distribution<double> nd;
  Eigen::MatrixXd A(4, 4);
  for (int i = 0; i < 16; ++i) A.data()[i] = 10.0 * nd(rng);
  auto loop = make_continuous_loop(4, [A](double, const double* x, double* y) {
    Eigen::Map<Eigen::VectorXd>(y, 4) = A * Eigen::Map<const Eigen::VectorXd>(x, 4);
  });
  const Eigen::Vector4d x(3.0, -250.0, 0.1, 1e3);  // states of very different scales
  const ContinuousLinearization lin = linearize_continuous(*loop, x);
  EXPECT_LE((lin.A - A).norm() / A.norm(), kLinearExactTol);
  EXPECT_LE((lin.F0 - A * x).norm(), 1e-12 * (A * x).norm());
}

TEST(Linearize, PendulumMatchesAnalyticJacobian) {
  const double g = 9.81, l = 0.7, b = 0.3;
  auto loop = make_continuous_loop(2, [=](double, const double* x, double* y) {
    y[0] = x[1];
    y[1] = -(g / l) * std::sin(x[0]) - b * x[1];
  });
  for (double theta : {0.0, 0.3, 2.5, -1.2}) {
    const Eigen::Vector2d x(theta, 0.4);
    Eigen::Matrix2d J;
    J << 0, 1, -(g / l) * std::cos(theta), -b;  // analytic, independent of the difference code
    EXPECT_LE((linearize_continuous(*loop, x).A - J).norm(), kSmoothTol * J.norm()) << "theta " << theta;
  }
}

TEST(Linearize, ZohOfDoubleIntegratorIsAnalytic) {
  Eigen::Matrix2d A;
  A << 0, 1, 0, 0;
  Eigen::Vector2d B(0, 1);
  Eigen::MatrixXd Ad, Bd;
  const double T = 0.37;
  zoh_discretization(A, B, T, Ad, Bd);
  Eigen::Matrix2d Ad_ref;
  Ad_ref << 1, T, 0, 1;
  EXPECT_LE((Ad - Ad_ref).norm(), 1e-14);
  EXPECT_NEAR(Bd(0, 0), T * T / 2, 1e-14);
  EXPECT_NEAR(Bd(1, 0), T, 1e-14);
}

TEST(Linearize, SampledDataMapMatchesZohFormulaAndIntegration) {
  Eigen::MatrixXd A(2, 2), B(2, 1), K(1, 2);
  A << 0, 1, 0, 0;
  B << 0, 1;
  K << 1, 1;
  const double T = 0.5;
  auto loop = make_linear_sampled_data_loop(A, B, K, T);
  const SampledDataLinearization lin = linearize_sampled_data(*loop, Eigen::Vector2d::Zero());
  Eigen::Matrix2d Phi_ref;  // A_d - B_d K with A_d = [[1, T], [0, 1]], B_d = [T^2/2, T]
  Phi_ref << 1 - T * T / 2, T - T * T / 2, -T, 1 - T;
  EXPECT_LE((lin.Phi - Phi_ref).norm(), kLinearExactTol);
  EXPECT_LE((lin.A_cl - (A - B * K)).norm(), kLinearExactTol);
  // Independent path: central differences through CVODE over one period (error ~ integration error / h).
  IntegratorOptions tight;
  tight.rtol = 1e-12;
  tight.atol = 1e-14;
  const Eigen::MatrixXd J = period_map_jacobian(*loop, Eigen::Vector2d(0.3, -0.2), 0.0, tight);
  EXPECT_LE((J - Phi_ref).norm(), 1e-6);
}

TEST(Linearize, FindsPendulumEquilibriumUnderConstantTorque) {
  const double g = 9.81, tau = 3.0;
  auto loop = make_continuous_loop(2, [=](double, const double* x, double* y) {
    y[0] = x[1];
    y[1] = -g * std::sin(x[0]) - 0.5 * x[1] + tau;
  });
  const EquilibriumResult r = find_equilibrium(*loop, Eigen::Vector2d(1.0, 0.5));
  ASSERT_EQ(r.status, EquilibriumStatus::kConverged) << r.message;
  EXPECT_NEAR(r.x[0], std::asin(tau / g), 1e-10);
  EXPECT_NEAR(r.x[1], 0.0, 1e-10);
}

TEST(Linearize, EquilibriumFinderReportsNoSolution) {
  auto loop = make_continuous_loop(1, [](double, const double* x, double* y) { y[0] = x[0] * x[0] + 1.0; });
  const EquilibriumResult r = find_equilibrium(*loop, Eigen::VectorXd::Constant(1, 0.5));
  EXPECT_NE(r.status, EquilibriumStatus::kConverged);
  EXPECT_FALSE(r.message.empty());
}

}  // namespace
}  // namespace mcv::verify
