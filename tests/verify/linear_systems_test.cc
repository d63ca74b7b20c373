// Spectra, stability margins and PBH stabilizability / detectability tests.

#include "verify/linear_systems.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"

namespace mcv::verify {
namespace {

using Eigen::MatrixXd;

TEST(LinearSystems, EigenvaluesOfAKnownMatrix) {
  // Companion matrix of (s + 1)(s^2 + 4): eigenvalues -1, +-2i.
  const MatrixXd A = (MatrixXd(3, 3) << 0, 1, 0, 0, 0, 1, -4, -4, -1).finished();
  const Eigen::VectorXcd ev = eigenvalues(A);
  ASSERT_EQ(ev.size(), 3);
  int found = 0;
  for (auto l : ev) {
    if (std::abs(l - std::complex<double>(-1, 0)) < 1e-12) ++found;
    if (std::abs(l - std::complex<double>(0, 2)) < 1e-12) ++found;
    if (std::abs(l - std::complex<double>(0, -2)) < 1e-12) ++found;
  }
  EXPECT_EQ(found, 3);
  EXPECT_NEAR(spectral_abscissa(A), 0.0, 1e-12);
  EXPECT_NEAR(spectral_radius(A), 2.0, 1e-12);
}

TEST(LinearSystems, StabilityMarginBothDomains) {
  const MatrixXd A = (MatrixXd(2, 2) << -0.5, 1, 0, -2).finished();
  const StabilityMargin c = stability_margin(A, TimeDomain::kContinuous, 0.1);
  EXPECT_TRUE(c.stable);
  EXPECT_DOUBLE_EQ(c.value, -0.5);
  EXPECT_DOUBLE_EQ(c.margin, 0.5);
  EXPECT_FALSE(stability_margin(A, TimeDomain::kContinuous, 0.6).stable);  // margin 0.5 < required 0.6
  const StabilityMargin d = stability_margin(A, TimeDomain::kDiscrete);
  EXPECT_FALSE(d.stable);
  EXPECT_DOUBLE_EQ(d.value, 2.0);
  EXPECT_DOUBLE_EQ(d.margin, -1.0);
}

TEST(LinearSystems, StabilizabilityPbh) {
  const MatrixXd A = (MatrixXd(2, 2) << 1, 0, 0, -1).finished();
  const MatrixXd B = (MatrixXd(2, 1) << 0, 1).finished();
  const PbhResult r = is_stabilizable(A, B, TimeDomain::kContinuous);
  EXPECT_FALSE(r.holds);
  EXPECT_EQ(r.eigenvalue, std::complex<double>(1, 0));
  EXPECT_LT(r.sigma_rel, 1e-15);
  EXPECT_EQ(r.message.rfind("not stabilizable: (A, B) has the uncontrollable eigenvalue 1 ", 0), 0u) << r.message;
  // The uncontrollable mode at -1 would be harmless: controlling the unstable one suffices.
  const MatrixXd B2 = (MatrixXd(2, 1) << 1, 0).finished();
  EXPECT_TRUE(is_stabilizable(A, B2, TimeDomain::kContinuous).holds);
  // Discrete: the mode 1 sits on the unit circle and is uncontrollable with B; 0.5 * A is Schur.
  EXPECT_FALSE(is_stabilizable(A, B, TimeDomain::kDiscrete).holds);
  EXPECT_TRUE(is_stabilizable(0.5 * A, B, TimeDomain::kDiscrete).holds);
}

TEST(LinearSystems, DetectabilityPbhWithComplexModes) {
  // Undamped oscillator unseen by C = [0 0 1]: unobservable eigenvalues +-i.
  const MatrixXd A = (MatrixXd(3, 3) << 0, 1, 0, -1, 0, 0, 0, 0, -1).finished();
  const MatrixXd C = (MatrixXd(1, 3) << 0, 0, 1).finished();
  const PbhResult r = is_detectable(A, C, TimeDomain::kContinuous);
  EXPECT_FALSE(r.holds);
  EXPECT_NEAR(std::abs(r.eigenvalue.imag()), 1.0, 1e-12);
  EXPECT_FALSE(is_observable_on_boundary(A, C, TimeDomain::kContinuous, 1e-8).holds);
  const MatrixXd C2 = (MatrixXd(1, 3) << 1, 0, 0).finished();
  EXPECT_TRUE(is_detectable(A, C2, TimeDomain::kContinuous).holds);
  // Near-rank-deficiency above the tolerance passes; below it fails.
  const MatrixXd Ce = (MatrixXd(1, 3) << 1e-6, 0, 1).finished();
  EXPECT_TRUE(is_detectable(A, Ce, TimeDomain::kContinuous).holds);
  EXPECT_FALSE(is_detectable(A, Ce, TimeDomain::kContinuous, 1e-5).holds);
}

TEST(LinearSystems, BadArguments) {
  EXPECT_THROW(eigenvalues(MatrixXd::Ones(2, 3)), InputError);
  try {
    is_stabilizable(MatrixXd::Identity(2, 2), MatrixXd::Ones(3, 1), TimeDomain::kContinuous);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "B: expected 2 rows (the rows of A) and at least one column, found 3 x 1");
  }
  EXPECT_THROW(is_detectable(MatrixXd::Identity(2, 2), MatrixXd::Ones(1, 2), TimeDomain::kDiscrete, -1.0),
               InputError);
  EXPECT_STREQ(to_string(TimeDomain::kDiscrete), "discrete");
}

}  // namespace
}  // namespace mcv::verify
