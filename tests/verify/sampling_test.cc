#include "verify/sampling.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/error.h"

namespace mcv::verify {
namespace {

// Binomial standard deviation of a fraction over N samples is sqrt(p(1-p)/N) <= 0.5/sqrt(N); 5 sigma.
double five_sigma(int N) { return 5.0 * 0.5 / std::sqrt(static_cast<double>(N)); }

TEST(Sampling, BallSamplesAreUniformInVolume) {
  const int n = 3, N = 4000;
  auto ball = make_ball(Eigen::Vector3d(1, -2, 0.5), 2.0);
  const Eigen::MatrixXd X = sample_set(*ball, N, 11);
  int inner = 0;
  for (int i = 0; i < N; ++i) {
    const double r = (X.col(i) - Eigen::Vector3d(1, -2, 0.5)).norm();
    ASSERT_LE(r, 2.0 + 1e-12);
    EXPECT_TRUE(ball->contains(X.col(i).data()));
    inner += r <= 1.0 ? 1 : 0;
  }
  EXPECT_NEAR(inner / double(N), std::pow(0.5, n), five_sigma(N));  // P(r <= R/2) = 2^-n
}

TEST(Sampling, BoxMarginIsSignedDistance) {
  auto box = make_box(Eigen::Vector2d(0, 0), Eigen::Vector2d(2, 1));
  const double inside[2] = {0.5, 0.8}, outside[2] = {3.0, 2.0};
  EXPECT_DOUBLE_EQ(box->margin(inside), 0.2);
  EXPECT_DOUBLE_EQ(box->margin(outside), -std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(box->sampling_volume(), 2.0);
}

TEST(Sampling, ComplementSamplesTheNearSideBand) {
  auto comp = make_complement(make_box(Eigen::Vector2d(-1, -1), Eigen::Vector2d(1, 1)), 0.5);
  const int N = 3000;
  const Eigen::MatrixXd X = sample_set(*comp, N, 3);
  for (int i = 0; i < N; ++i) {
    const double m = comp->margin(X.col(i).data());  // positive outside the box
    ASSERT_GT(m, 0.0);
    ASSERT_LE(m, 0.5 + 1e-12);
  }
  // Steiner: band area = perimeter * w + pi w^2 = 8 * 0.5 + pi / 4.
  EXPECT_NEAR(comp->sampling_volume(), 4.0 + M_PI / 4.0, 1e-12);
  auto shell = make_complement(make_ball(Eigen::Vector2d(0, 0), 1.0), 1.0);
  const Eigen::MatrixXd Y = sample_set(*shell, N, 4);
  int outer = 0;  // fraction with r > sqrt(2.5): (4 - 2.5) / (4 - 1) = 0.5 of the shell's area
  for (int i = 0; i < N; ++i) {
    const double r = Y.col(i).norm();
    ASSERT_GT(r, 1.0);
    ASSERT_LE(r, 2.0 + 1e-12);
    outer += r > std::sqrt(2.5) ? 1 : 0;
  }
  EXPECT_NEAR(outer / double(N), 0.5, five_sigma(N));
}

TEST(Sampling, UnionIsUniformOverOverlaps) {
  std::vector<std::unique_ptr<Set>> parts;
  parts.push_back(make_box(Eigen::VectorXd::Constant(1, 0.0), Eigen::VectorXd::Constant(1, 2.0)));
  parts.push_back(make_box(Eigen::VectorXd::Constant(1, 1.0), Eigen::VectorXd::Constant(1, 3.0)));
  auto u = make_union(std::move(parts));
  const int N = 6000;
  const Eigen::MatrixXd X = sample_set(*u, N, 5);
  int overlap = 0;
  for (int i = 0; i < N; ++i) {
    ASSERT_GE(X(0, i), 0.0);
    ASSERT_LE(X(0, i), 3.0);
    overlap += (X(0, i) >= 1.0 && X(0, i) <= 2.0) ? 1 : 0;
  }
  EXPECT_NEAR(overlap / double(N), 1.0 / 3.0, five_sigma(N));  // uniform on [0, 3]
  const double x = 2.5;
  EXPECT_DOUBLE_EQ(u->margin(&x), 0.5);
}

TEST(Sampling, SafeSetSamplerHitsTheBoundaryBand) {
  ScalarFunction phi;
  phi.dimension = 2;
  phi.value = [](const double* x) { return x[0] * x[0] + x[1] * x[1] - 1.0; };
  auto region = make_box(Eigen::Vector2d(-2, -2), Eigen::Vector2d(2, 2));
  SafeSetSampler s;
  s.delta = 0.05;
  s.boundary_fraction = 1.0;
  for (std::uint64_t i = 0; i < 200; ++i) {
    Rng rng = sample_stream(9, i);
    Eigen::Vector2d x;
    s.sample(phi, *region, rng, x.data());
    const double v = phi.value(x.data());
    ASSERT_LE(v, 0.0);
    ASSERT_GE(v, -0.05 - 1e-9);
  }
  s.boundary_fraction = 0.0;
  Rng rng = sample_stream(9, 1000);
  Eigen::Vector2d x;
  s.sample(phi, *region, rng, x.data());
  EXPECT_LE(phi.value(x.data()), 0.0);
  ScalarFunction empty = phi;
  empty.value = [](const double*) { return 1.0; };
  s.max_attempts = 50;
  EXPECT_THROW(s.sample(empty, *region, rng, x.data()), NumericalError);
}

TEST(Sampling, BoundFormulas) {
  EXPECT_DOUBLE_EQ(sample_bound_epsilon(1000, 1e-6), std::log(1e6) / 1000.0);
  const std::size_t N = samples_needed(0.01, 1e-6);
  EXPECT_LE(sample_bound_epsilon(N, 1e-6), 0.01);
  EXPECT_GT(sample_bound_epsilon(N - 1, 1e-6), 0.01);
  const SampleStatistics ok = make_statistics(500, 500, 1, 1e-3);
  EXPECT_DOUBLE_EQ(ok.epsilon, std::log(1e3) / 500.0);
  EXPECT_TRUE(std::isnan(make_statistics(500, 499, 1, 1e-3).epsilon));
  EXPECT_THROW(sample_bound_epsilon(0, 0.1), InputError);
  EXPECT_THROW(sample_bound_epsilon(10, 1.5), InputError);
}

// A bound epsilon >= 1 says nothing: N <= ln(1/beta) passing samples certify nothing, and the reason says how
// many would.
TEST(Sampling, VacuousBoundsAreNamed) {
  const SampleStatistics four = make_statistics(4, 4, 1, 0.01);  // ln(100)/4 = 1.151
  EXPECT_FALSE(four.bounds_something());
  EXPECT_EQ(four.vacuous_reason(),
            "all 4 samples pass, but epsilon = ln(1/beta)/N = 1.15129 >= 1 bounds nothing: at least 5 samples are "
            "needed at confidence 0.99");
  EXPECT_TRUE(make_statistics(5, 5, 1, 0.01).bounds_something());  // 0.921
  EXPECT_FALSE(make_statistics(100, 99, 1, 0.01).bounds_something());  // a failed sample: no bound at all
  EXPECT_TRUE(make_statistics(4, 4, 1, 0.01).bounds_something(std::numeric_limits<double>::infinity()));
}

TEST(Sampling, ConfidenceAndBetaAreChecked) {
  EXPECT_NEAR(beta_from_confidence(0.999, "f"), 1e-3, 1e-15);
  EXPECT_DOUBLE_EQ(checked_beta(1e-6, "f"), 1e-6);
  for (double bad : {0.5, 0.01, 0.0, 1.0, -1.0, 2.0, double(NAN)}) EXPECT_THROW(beta_from_confidence(bad, "f"), InputError) << bad;
  for (double bad : {0.5, 0.99, 0.0, 1.0, double(NAN)}) EXPECT_THROW(checked_beta(bad, "f"), InputError) << bad;
}

TEST(Sampling, RejectsEmptySets) {
  EXPECT_THROW(make_box(Eigen::Vector2d(0, 1), Eigen::Vector2d(1, 0)), InputError);
  EXPECT_THROW(make_ball(Eigen::Vector2d(0, 0), 0.0), InputError);
  EXPECT_THROW(make_ball(Eigen::Vector2d(0, 0), std::nan("")), InputError);
  EXPECT_THROW(make_union({}), InputError);
}

TEST(Sampling, SamplesDependOnlyOnSeedAndIndex) {
  auto ball = make_ball(Eigen::Vector2d(0, 0), 1.0);
  const Eigen::MatrixXd a = sample_set(*ball, 10, 42), b = sample_set(*ball, 20, 42);
  EXPECT_EQ(a, b.leftCols(10));
}

}  // namespace
}  // namespace mcv::verify
