#include "verify/safety_index.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "core/rng.h"

namespace mcv::verify {
namespace {

TEST(SafetyIndex, EnergyFormValueAndGradient) {
  EnergySafetyIndex e{0.3, 2.0, 0.5};
  e.validate();
  EXPECT_DOUBLE_EQ(e.value(0.3, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(e.value(1.0, -0.2), 0.09 - 1.0 + 0.1);
  const double d = 0.7, dd = 0.4, h = 1e-6;
  const Eigen::Vector2d g = e.gradient(d, dd);
  EXPECT_NEAR(g[0], (e.value(d + h, dd) - e.value(d - h, dd)) / (2 * h), 1e-8);
  EXPECT_NEAR(g[1], (e.value(d, dd + h) - e.value(d, dd - h)) / (2 * h), 1e-8);
  EXPECT_THROW((EnergySafetyIndex{0.0, 1.0, 1.0}.validate()), InputError);
  EXPECT_THROW((EnergySafetyIndex{0.1, 1.0, -1.0}.validate()), InputError);
}

TEST(SafetyIndex, HalfSpaceAndBoxFeasibility) {
  // Double integrator x = (p, v), f = (v, 0), g = (0, 1); phi = p - 0.8 + 0.5 v, grad = (1, 0.5).
  const Eigen::Vector2d grad(1.0, 0.5), f(0.6, 0.0);
  const Eigen::MatrixXd g = (Eigen::MatrixXd(2, 1) << 0.0, 1.0).finished();
  const SafeControlHalfSpace h = safe_control_halfspace(grad, f, g, 0.1);
  EXPECT_DOUBLE_EQ(h.L[0], 0.5);
  EXPECT_DOUBLE_EQ(h.S, -0.1 - 0.6);
  // 0.5 u <= -0.7 needs u <= -1.4: infeasible with |u| <= 1, feasible with |u| <= 2.
  const FeasibilityResult a = halfspace_feasibility(h, Eigen::VectorXd::Constant(1, -1), Eigen::VectorXd::Constant(1, 1));
  EXPECT_EQ(a.status, FeasibilityStatus::kInfeasible);
  EXPECT_DOUBLE_EQ(a.slack, -0.7 + 0.5);
  const FeasibilityResult b = halfspace_feasibility(h, Eigen::VectorXd::Constant(1, -2), Eigen::VectorXd::Constant(1, 2));
  EXPECT_EQ(b.status, FeasibilityStatus::kFeasible);
  EXPECT_DOUBLE_EQ(b.u_best[0], -2.0);
}

// Brute force: the projection's optimality against random feasible points (a convex QP's minimiser is no worse
// than any feasible point), and the KKT structure u = clip(u_nom - lambda L).
TEST(SafetyIndex, ProjectionIsTheConstrainedMinimiser) {
  Rng rng(3);
  std::uniform_real_distribution<double> U(-2.0, 2.0);
  for (int trial = 0; trial < 50; ++trial) {
    SafeControlHalfSpace h;
    h.L = Eigen::Vector3d(U(rng), U(rng), U(rng));
    h.S = U(rng);
    const Eigen::Vector3d lo(-1, -1.5, -0.5), hi(1, 0.5, 2), un(U(rng), U(rng), U(rng));
    const SafeProjection p = project_safe_control(un, h, lo, hi);
    const FeasibilityResult feas = halfspace_feasibility(h, lo, hi);
    ASSERT_EQ(p.status, feas.status);
    if (p.status != FeasibilityStatus::kFeasible) continue;
    ASSERT_LE(h.L.dot(p.u), h.S + 1e-12);
    ASSERT_TRUE((p.u.array() >= lo.array() - 1e-15).all() && (p.u.array() <= hi.array() + 1e-15).all());
    EXPECT_GE(p.multiplier, 0.0);
    const Eigen::Vector3d kkt = (un - p.multiplier * h.L).cwiseMax(lo).cwiseMin(hi);
    EXPECT_LE((kkt - p.u).norm(), 1e-12);
    const double best = (p.u - un).squaredNorm();
    for (int k = 0; k < 200; ++k) {
      Eigen::Vector3d v;
      for (int i = 0; i < 3; ++i) v[i] = lo[i] + (hi[i] - lo[i]) * (U(rng) + 2.0) / 4.0;
      if (h.L.dot(v) <= h.S) {
        EXPECT_GE((v - un).squaredNorm(), best - 1e-12);
      }
    }
  }
}

TEST(SafetyIndex, ProjectionKeepsASafeNominal) {
  SafeControlHalfSpace h{Eigen::Vector2d(1.0, 0.0), 1.0};
  const SafeProjection p = project_safe_control(Eigen::Vector2d(0.5, 0.3), h, Eigen::Vector2d(-1, -1), Eigen::Vector2d(1, 1));
  EXPECT_EQ(p.status, FeasibilityStatus::kFeasible);
  EXPECT_FALSE(p.active);
  EXPECT_EQ(p.u, Eigen::Vector2d(0.5, 0.3));
}

}  // namespace
}  // namespace mcv::verify
