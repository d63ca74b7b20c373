// Tests of verify/level_set_cover.h: exact uniform sampling of sets far smaller than their region (ellipses of
// < 0.1 % of the box in 2-D and 4-D), provably empty sets, bands, the plain-rejection fallback, the half-space set
// sampled through a cover, and the safe-set sampler and feasibility obligation driven by a cover.

#include "verify/level_set_cover.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "core/error.h"
#include "lang/expression.h"
#include "verify/invariance_spec.h"
#include "verify/obligations.h"

namespace mcv::verify {
namespace {

// Every statistic below is compared with its exact value within kSigmas standard errors of its estimate from N
// i.i.d. samples: a false failure has probability < 6e-7 per statistic (normal tail), and fewer than 20
// statistics are tested.
constexpr double kSigmas = 5.0;
constexpr std::size_t kSamples = 20000;
constexpr double kPi = 3.14159265358979323846;

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::vector<std::string> names(int n) {
  std::vector<std::string> v;
  for (int i = 0; i < n; ++i) v.push_back("x" + std::to_string(i));
  return v;
}

// phi(x) = (x - c)' P (x - c) - r^2 as an expression, so that it carries an interval enclosure.
ScalarFunction ellipse_phi(const Eigen::MatrixXd& P, const Eigen::VectorXd& c, double r) {
  const int n = static_cast<int>(c.size());
  std::string text;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      text += "+ " + num(P(i, j)) + " * (x" + std::to_string(i) + " - " + num(c[i]) + ") * (x" +
              std::to_string(j) + " - " + num(c[j]) + ") ";
  text += "- " + num(r * r);
  return scalar_function(lang::Expression::parse(text, names(n), "test"));
}

double unit_ball_volume(int n) { return std::pow(kPi, 0.5 * n) / std::tgamma(0.5 * n + 1.0); }

// N x n samples of the cover's set from per-sample streams.
Eigen::MatrixXd draw(const LevelSetCover& cover, std::size_t N, std::uint64_t seed) {
  Eigen::MatrixXd X(cover.dimension(), static_cast<Eigen::Index>(N));
  for (std::size_t i = 0; i < N; ++i) {
    Rng rng = sample_stream(seed, i);
    cover.sample(rng, X.col(static_cast<Eigen::Index>(i)).data());
  }
  return X;
}

// The samples, whitened to u = L'(x - c) / r with P = L L', must be uniform in the unit ball of R^n: mean 0,
// covariance I / (n + 2) (E u_i^2 = 1/(n+2), E u_i^4 = 3/((n+2)(n+4)), E u_i^2 u_j^2 = 1/((n+2)(n+4))), and
// |u|^n uniform on [0, 1] (half of them below 1/2). A linear map takes the uniform distribution on the ellipse
// to that on the ball, so these are the ellipse's exact mean and covariance.
void expect_uniform_on_ellipse(const Eigen::MatrixXd& X, const Eigen::MatrixXd& P, const Eigen::VectorXd& c,
                               double r) {
  const int n = static_cast<int>(c.size());
  const double N = static_cast<double>(X.cols());
  const Eigen::MatrixXd L = P.llt().matrixL();
  const Eigen::MatrixXd U = (L.transpose() * (X.colwise() - c)) / r;
  const Eigen::VectorXd mean = U.rowwise().mean();
  const Eigen::MatrixXd centred = U.colwise() - mean;
  const Eigen::MatrixXd cov = centred * centred.transpose() / (N - 1.0);
  const double m2 = 1.0 / (n + 2), m4 = 3.0 / ((n + 2) * (n + 4)), m22 = 1.0 / ((n + 2) * (n + 4));
  for (int i = 0; i < n; ++i) {
    EXPECT_NEAR(mean[i], 0.0, kSigmas * std::sqrt(m2 / N)) << "mean " << i;
    EXPECT_NEAR(cov(i, i), m2, kSigmas * std::sqrt((m4 - m2 * m2) / N)) << "variance " << i;
    for (int j = 0; j < i; ++j) EXPECT_NEAR(cov(i, j), 0.0, kSigmas * std::sqrt(m22 / N)) << "covariance " << i << j;
  }
  double inner = 0.0;
  for (Eigen::Index k = 0; k < U.cols(); ++k) inner += std::pow(U.col(k).norm(), n) <= 0.5 ? 1.0 : 0.0;
  EXPECT_NEAR(inner / N, 0.5, kSigmas * 0.5 / std::sqrt(N)) << "radial distribution";
}

struct EllipseCase {
  Eigen::MatrixXd P;
  Eigen::VectorXd c;
  double r, half_width;  // region [-half_width, half_width]^n
};

void check_small_ellipse(const EllipseCase& e, std::uint64_t seed) {
  const int n = static_cast<int>(e.c.size());
  const ScalarFunction phi = ellipse_phi(e.P, e.c, e.r);
  const auto region = make_box(Eigen::VectorXd::Constant(n, -e.half_width), Eigen::VectorXd::Constant(n, e.half_width));
  const double set_volume = unit_ball_volume(n) * std::pow(e.r, n) / std::sqrt(e.P.determinant());
  const double plain_rate = set_volume / region->sampling_volume();
  ASSERT_LT(plain_rate, 1e-3) << "the case must be under 0.1 % of the region";

  const LevelSetCover cover(phi, *region, -std::numeric_limits<double>::infinity(), 0.0);
  ASSERT_FALSE(cover.provably_empty());
  EXPECT_TRUE(cover.has_enclosure());
  EXPECT_GE(cover.cover_volume(), set_volume);  // the cover contains the set
  const Eigen::MatrixXd X = draw(cover, kSamples, seed);
  for (Eigen::Index k = 0; k < X.cols(); ++k) ASSERT_LE(phi.value(X.col(k).data()), 0.0) << "sample " << k;
  expect_uniform_on_ellipse(X, e.P, e.c, e.r);

  // Acceptance: vol(set) / vol(cover), far above plain rejection's vol(set) / vol(region). The estimate of
  // vol(set) it implies agrees with the exact volume within kSigmas binomial standard errors.
  const double rate = cover.acceptance_rate(), draws = static_cast<double>(cover.draws());
  EXPECT_GT(rate, 100.0 * plain_rate) << "cover " << rate << ", plain " << plain_rate;
  EXPECT_NEAR(rate * cover.cover_volume(), set_volume,
              kSigmas * std::sqrt(rate * (1.0 - rate) / draws) * cover.cover_volume());
  std::printf("n = %d: the set is %.3g of the region (plain rejection's acceptance); through %zu boxes covering "
              "%.3g of the region the acceptance is %.3f\n",
              n, plain_rate, cover.boxes(), cover.cover_volume() / region->sampling_volume(), rate);
}

TEST(LevelSetCover, SamplesASmallEllipseUniformlyIn2D) {
  EllipseCase e;
  e.P = (Eigen::Matrix2d() << 2.0, 0.6, 0.6, 1.0).finished();
  e.c = Eigen::Vector2d(1.5, -2.0);
  e.r = 0.25;
  e.half_width = 10.0;
  check_small_ellipse(e, 21);
}

TEST(LevelSetCover, SamplesASmallEllipsoidUniformlyIn4D) {
  EllipseCase e;
  e.P.resize(4, 4);
  e.P << 3.0, 0.5, 0.0, 0.2,
         0.5, 2.0, 0.3, 0.0,
         0.0, 0.3, 1.5, 0.1,
         0.2, 0.0, 0.1, 1.0;
  e.c = (Eigen::Vector4d() << 0.5, -1.0, 0.25, 2.0).finished();
  e.r = 0.4;
  e.half_width = 5.0;
  check_small_ellipse(e, 22);
}

TEST(LevelSetCover, EmptySetsAreProvablyEmpty) {
  const auto region = make_box(Eigen::Vector2d(-10, -10), Eigen::Vector2d(10, 10));
  const auto never = scalar_function(lang::Expression::parse("x0**2 + x1**2 + 1", names(2), "test"));
  const auto elsewhere = scalar_function(lang::Expression::parse("(x0 - 20)**2 + (x1 - 20)**2 - 1", names(2), "test"));
  for (const ScalarFunction* phi : {&never, &elsewhere}) {
    const LevelSetCover cover(*phi, *region, -std::numeric_limits<double>::infinity(), 0.0);
    EXPECT_TRUE(cover.provably_empty());
    EXPECT_EQ(cover.to_json()["provably_empty"], true);
    Rng rng(1);
    Eigen::Vector2d x;
    try {
      cover.sample(rng, x.data());
      ADD_FAILURE() << "sampled an empty set";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("provably empty"), std::string::npos) << e.what();
    }
  }
}

TEST(LevelSetCover, SamplesABandUniformly) {
  const auto phi = scalar_function(lang::Expression::parse("x0**2 + x1**2 - 1", names(2), "test"));
  const auto region = make_box(Eigen::Vector2d(-3, -3), Eigen::Vector2d(3, 3));
  const LevelSetCover band(phi, *region, -0.1, 0.0);
  EXPECT_EQ(band.set_description(), "-0.1 <= phi <= 0");
  const Eigen::MatrixXd X = draw(band, kSamples, 5);
  double lower_half = 0.0;  // r^2 is uniform on [0.9, 1] for the uniform distribution on the annulus
  for (Eigen::Index k = 0; k < X.cols(); ++k) {
    const double v = phi.value(X.col(k).data());
    ASSERT_LE(v, 0.0);
    ASSERT_GE(v, -0.1);
    lower_half += v <= -0.05 ? 1.0 : 0.0;
  }
  EXPECT_NEAR(lower_half / kSamples, 0.5, kSigmas * 0.5 / std::sqrt(static_cast<double>(kSamples)));
}

TEST(LevelSetCover, WithoutAnEnclosureItFallsBackToPlainRejectionAndSaysSo) {
  ScalarFunction phi;
  phi.dimension = 2;
  phi.value = [](const double* x) { return x[0] * x[0] + x[1] * x[1] - 1.0; };
  const auto region = make_box(Eigen::Vector2d(-2, -2), Eigen::Vector2d(2, 2));
  const LevelSetCover cover(phi, *region, -std::numeric_limits<double>::infinity(), 0.0);
  EXPECT_FALSE(cover.has_enclosure());
  EXPECT_EQ(cover.boxes(), 1u);
  EXPECT_NE(cover.method().find("plain rejection"), std::string::npos);
  const Eigen::MatrixXd X = draw(cover, 2000, 6);
  for (Eigen::Index k = 0; k < X.cols(); ++k) ASSERT_LE(phi.value(X.col(k).data()), 0.0);
  EXPECT_NEAR(cover.acceptance_rate(), kPi / 16.0, kSigmas * 0.5 / std::sqrt(static_cast<double>(cover.draws())));
}

TEST(LevelSetCover, SafeSetSamplerDrawsFromItsCover) {
  const auto phi = scalar_function(lang::Expression::parse("x0**2 + x1**2 - 0.01", names(2), "test"));
  const auto region = make_box(Eigen::Vector2d(-50, -50), Eigen::Vector2d(50, 50));  // the disc: 3e-6 of it
  SafeSetSampler s;
  s.cover = std::make_shared<const LevelSetCover>(phi, *region, -std::numeric_limits<double>::infinity(), 0.0);
  for (std::uint64_t i = 0; i < 500; ++i) {
    Rng rng = sample_stream(3, i);
    Eigen::Vector2d x;
    s.sample(phi, *region, rng, x.data());
    ASSERT_LE(phi.value(x.data()), 0.0);
  }
  EXPECT_EQ(s.cover->accepted(), 500u);
}

// The feasibility obligation at states of the band {-0.1 <= phi <= 0} drawn exactly through a cover: a single
// integrator x' = u with |u_i| <= 1 can always make phi = |x|^2 - 1 decrease at rate 0.5 there.
TEST(LevelSetCover, FeasibilityObligationOnAnExactBand) {
  const auto phi = scalar_function(lang::Expression::parse("x0**2 + x1**2 - 1", names(2), "test"));
  const auto region = make_box(Eigen::Vector2d(-4, -4), Eigen::Vector2d(4, 4));
  ControlAffineModel model;
  model.n = model.m = 2;
  model.eval = [](const double*, double* f, double* g) {
    f[0] = f[1] = 0.0;
    g[0] = g[3] = 1.0;
    g[1] = g[2] = 0.0;
  };
  FeasibilityOptions o;
  o.sampling.samples = 300;
  o.eta = 0.5;
  o.sampler.cover = std::make_shared<const LevelSetCover>(phi, *region, -0.1, 0.0);
  const Obligation ob = check_safety_feasibility(model, phi, *region, -Eigen::Vector2d::Ones(), Eigen::Vector2d::Ones(), o);
  EXPECT_EQ(ob.status, ObligationStatus::kCertified) << ob.message;
  EXPECT_EQ(o.sampler.cover->accepted(), 300u);
}

TEST(LevelSetCover, HalfSpaceIsSampledOnItsNearSideWithinTheBox) {
  const double band = 0.5;
  const auto h = make_halfspace(Eigen::Vector2d(1, 1), 1.0, band, Eigen::Vector2d(-3, -3), Eigen::Vector2d(3, 3));
  const Eigen::MatrixXd X = sample_set(*h, 4000, 8);
  for (Eigen::Index k = 0; k < X.cols(); ++k) {
    const double m = h->margin(X.col(k).data());  // (x + y - 1) / sqrt(2)
    ASSERT_NEAR(m, (X(0, k) + X(1, k) - 1.0) / std::sqrt(2.0), 1e-12);
    ASSERT_GE(m, 0.0);
    ASSERT_LE(m, band);
    ASSERT_LE(X.col(k).cwiseAbs().maxCoeff(), 3.0);
  }
  // {1 <= x + y <= 1 + band sqrt(2)} within [-3, 3]^2: the integral of (6 - s) ds over that range of s = x + y.
  const double s1 = 1.0 + band * std::sqrt(2.0);
  const double area = 6.0 * (s1 - 1.0) - 0.5 * (s1 * s1 - 1.0);
  EXPECT_NEAR(h->sampling_volume(), area, 0.03 * area);  // a 20000-draw estimate: 5 sigma is about 2 %
  const double far[2] = {10.0, 10.0};
  EXPECT_TRUE(h->contains(far));
  EXPECT_THROW(make_halfspace(Eigen::Vector2d(1, 0), 10.0, band, Eigen::Vector2d(-3, -3), Eigen::Vector2d(3, 3)),
               InputError);
  EXPECT_THROW(make_halfspace(Eigen::Vector2d(0, 0), 1.0, band, Eigen::Vector2d(-3, -3), Eigen::Vector2d(3, 3)),
               InputError);
}

TEST(LevelSetCover, RejectsBadArguments) {
  const auto phi = scalar_function(lang::Expression::parse("x0 + x1", names(2), "test"));
  const auto region = make_box(Eigen::Vector2d(-1, -1), Eigen::Vector2d(1, 1));
  EXPECT_THROW(LevelSetCover(phi, *region, 1.0, 0.0), InputError);
  LevelSetCoverOptions o;
  o.max_boxes = 0;
  EXPECT_THROW(LevelSetCover(phi, *region, -1.0, 0.0, o), InputError);
  const auto wrong = make_box(Eigen::Vector3d(-1, -1, -1), Eigen::Vector3d(1, 1, 1));
  EXPECT_THROW(LevelSetCover(phi, *wrong, -1.0, 0.0), InputError);
}

}  // namespace
}  // namespace mcv::verify
