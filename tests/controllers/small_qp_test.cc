// Our dense dual active-set QP solver against CGAL's exact solutions (Gmpzf) on random instances shaped like the
// SafeController's projection (7 torques, mass-matrix metric, box limits and a few half-spaces), feasible and
// infeasible, and on hand-checked small cases.

#include <gtest/gtest.h>

#include <random>

#include "controllers/small_qp.h"
#include "geometry/exact_qp.h"

namespace mcv::controllers {
namespace {

// CGAL's optimum is exact (rounded once to double); ours accumulates round-off over a few active-set steps on
// well-conditioned data (condition numbers below ~1e3 here): 1e-7 relative to the solution's scale.
constexpr double kAgreement = 1e-7;

struct Instance {
  Eigen::MatrixXd M, A;
  Eigen::VectorXd x0, b;
};

// M = R R' + 0.05 I (an SPD "mass matrix"), x0 ~ 30 N m, |x| <= limit, plus `rows` random half-spaces whose
// offsets are drawn so that some cut x0 off.
Instance random_instance(std::mt19937_64& rng, int rows, double limit) {
  std::normal_distribution<double> g(0.0, 1.0);
  const int n = 7;
  Instance I;
  Eigen::MatrixXd R(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) R(i, j) = 0.5 * g(rng);
  I.M = R * R.transpose() + 0.05 * Eigen::MatrixXd::Identity(n, n);
  I.x0.resize(n);
  for (int i = 0; i < n; ++i) I.x0[i] = 30.0 * g(rng);
  I.A.resize(2 * n + rows, n);
  I.b.resize(2 * n + rows);
  I.A.topRows(n) = Eigen::MatrixXd::Identity(n, n);
  I.A.middleRows(n, n) = -Eigen::MatrixXd::Identity(n, n);
  I.b.head(2 * n).setConstant(limit);
  for (int r = 0; r < rows; ++r) {
    Eigen::VectorXd a(n);
    for (int i = 0; i < n; ++i) a[i] = g(rng);
    I.A.row(2 * n + r) = a.transpose();
    I.b[2 * n + r] = a.dot(I.x0) - 20.0 * std::abs(g(rng)) * a.norm() + 10.0 * g(rng);
  }
  return I;
}

TEST(SmallQp, AgreesWithCgalsExactSolutionsOnRandomInstances) {
  std::mt19937_64 rng(20261218);
  int feasible = 0, infeasible = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int rows = 1 + trial % 6;
    const double limit = trial % 5 == 0 ? 3.0 : 40.0;  // tight limits make some instances infeasible
    const Instance I = random_instance(rng, rows, limit);
    const Eigen::MatrixXd G = I.M.inverse();  // the metric M^-1, given to ours through its inverse M
    const Eigen::MatrixXd Gs = 0.5 * (G + G.transpose());
    const geometry::ExactQpResult exact = geometry::solve_exact_qp(Gs, -Gs * I.x0, I.A, I.b);
    const SmallQpResult ours = solve_small_qp(Gs.inverse(), I.x0, I.A, I.b, 1e-9);
    ASSERT_NE(ours.status, SmallQpResult::Status::kIterationLimit) << trial;
    EXPECT_EQ(ours.status == SmallQpResult::Status::kSolved, exact.feasible) << "trial " << trial;
    if (!exact.feasible) {
      ++infeasible;
      continue;
    }
    ++feasible;
    ASSERT_EQ(ours.status, SmallQpResult::Status::kSolved) << trial;
    const double scale = std::max(1.0, exact.x.norm());
    EXPECT_LT((ours.x - exact.x).norm(), kAgreement * scale) << "trial " << trial;
    EXPECT_LE((I.A * ours.x - I.b).maxCoeff(), 1e-9 * scale) << "trial " << trial;
    for (int j = 0; j < ours.multipliers.size(); ++j) EXPECT_GE(ours.multipliers[j], 0.0);
  }
  EXPECT_GT(feasible, 150);
  EXPECT_GT(infeasible, 5);  // both outcomes were exercised
}

TEST(SmallQp, HandCheckedProjectionOntoAHalfPlane) {
  // min 0.5 |x - (2, 2)|^2 s.t. x1 + x2 <= 2: the projection (1, 1); x - x0 + lambda (1, 1) = 0 gives lambda = 1.
  Eigen::MatrixXd A(1, 2);
  A << 1, 1;
  const SmallQpResult r =
      solve_small_qp(Eigen::MatrixXd::Identity(2, 2), Eigen::Vector2d(2, 2), A, Eigen::VectorXd::Constant(1, 2.0));
  ASSERT_EQ(r.status, SmallQpResult::Status::kSolved);
  EXPECT_NEAR(r.x[0], 1.0, 1e-14);
  EXPECT_NEAR(r.x[1], 1.0, 1e-14);
  ASSERT_EQ(r.active.size(), 1u);
  EXPECT_NEAR(r.multipliers[0], 1.0, 1e-14);
  // x1 <= -1 and -x1 <= -1 (x1 >= 1): infeasible.
  Eigen::MatrixXd B(2, 2);
  B << 1, 0, -1, 0;
  const SmallQpResult bad = solve_small_qp(Eigen::MatrixXd::Identity(2, 2), Eigen::Vector2d(0, 0), B,
                                           Eigen::Vector2d(-1, -1));
  EXPECT_EQ(bad.status, SmallQpResult::Status::kInfeasible);
}

}  // namespace
}  // namespace mcv::controllers
