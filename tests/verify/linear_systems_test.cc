// Spectra, stability margins and the staircase stabilizability / detectability tests, at badly scaled systems too.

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

TEST(LinearSystems, StabilizabilityStaircase) {
  const MatrixXd A = (MatrixXd(2, 2) << 1, 0, 0, -1).finished();
  const MatrixXd B = (MatrixXd(2, 1) << 0, 1).finished();
  const StructureResult r = is_stabilizable(A, B, TimeDomain::kContinuous);
  EXPECT_FALSE(r.holds);
  EXPECT_EQ(r.order, 1);
  EXPECT_NEAR(std::abs(r.eigenvalue - 1.0), 0.0, 1e-15);  // the balanced, reduced A: exact up to rounding
  EXPECT_EQ(r.message.rfind("not stabilizable: (A, B) has the uncontrollable eigenvalue 1 ", 0), 0u) << r.message;
  EXPECT_NE(r.message.find("1 of 2 states controllable"), std::string::npos) << r.message;
  // The uncontrollable mode at -1 would be harmless: controlling the unstable one suffices.
  const MatrixXd B2 = (MatrixXd(2, 1) << 1, 0).finished();
  const StructureResult r2 = is_stabilizable(A, B2, TimeDomain::kContinuous);
  EXPECT_TRUE(r2.holds);
  EXPECT_EQ(r2.order, 1);
  ASSERT_EQ(r2.hidden_eigenvalues.size(), 1);
  EXPECT_NEAR(r2.hidden_eigenvalues(0).real(), -1.0, 1e-15);
  // Discrete: the mode 1 sits on the unit circle and is uncontrollable with B; 0.5 * A is Schur.
  EXPECT_FALSE(is_stabilizable(A, B, TimeDomain::kDiscrete).holds);
  EXPECT_TRUE(is_stabilizable(0.5 * A, B, TimeDomain::kDiscrete).holds);
  // No input at all: nothing is controllable.
  EXPECT_EQ(is_stabilizable(-A.cwiseAbs(), MatrixXd::Zero(2, 1), TimeDomain::kContinuous).order, 0);
}

TEST(LinearSystems, DetectabilityWithComplexModes) {
  // Undamped oscillator unseen by C = [0 0 1]: unobservable eigenvalues +-i.
  const MatrixXd A = (MatrixXd(3, 3) << 0, 1, 0, -1, 0, 0, 0, 0, -1).finished();
  const MatrixXd C = (MatrixXd(1, 3) << 0, 0, 1).finished();
  const StructureResult r = is_detectable(A, C, TimeDomain::kContinuous);
  EXPECT_FALSE(r.holds);
  EXPECT_EQ(r.order, 1);
  EXPECT_NEAR(r.eigenvalue.imag(), 1.0, 1e-12);  // of the pair, the one with Im > 0 is named
  EXPECT_FALSE(is_observable_on_boundary(A, C, TimeDomain::kContinuous, 1e-8).holds);
  const MatrixXd C2 = (MatrixXd(1, 3) << 1, 0, 0).finished();
  EXPECT_TRUE(is_detectable(A, C2, TimeDomain::kContinuous).holds);
  // A small but exact coupling is structure, not rounding: observed at the default tolerance, not at 1e-5.
  const MatrixXd Ce = (MatrixXd(1, 3) << 1e-6, 0, 1).finished();
  EXPECT_TRUE(is_detectable(A, Ce, TimeDomain::kContinuous).holds);
  EXPECT_EQ(is_detectable(A, Ce, TimeDomain::kContinuous).order, 3);
  EXPECT_FALSE(is_detectable(A, Ce, TimeDomain::kContinuous, 1e-5).holds);
}

// Spreads of the state scaling covered by the scale-invariance tests (the issue asks for up to 1e8).
const double kSpreads[] = {1.0, 1e2, 1e4, 1e6, 1e8};
// Relative accuracy expected of a hidden eigenvalue of a badly scaled system: balancing restores the scaling up
// to powers of 2, after which the eigenvalue of the 1 x 1 hidden block is exact to a few eps of the balanced
// ||A|| (the spread multiplies the unbalanced entries, not the balanced ones).
constexpr double kHiddenEigenvalueTol = 1e-9;

// x = T z with T = diag(1, sqrt(s), s): the same system in other state units. A -> T^-1 A T, B -> T^-1 B,
// C -> C T; the input scaled by 1 / s too.
struct Scaled {
  MatrixXd A, B, C;
};
Scaled in_units(const MatrixXd& A, const MatrixXd& B, const MatrixXd& C, double s) {
  const Eigen::Vector3d t(1.0, std::sqrt(s), s);
  const MatrixXd T = t.asDiagonal(), Ti = t.cwiseInverse().asDiagonal();
  return {Ti * A * T, Ti * B / s, C * T};
}

TEST(LinearSystems, ControllableSystemsAcceptedAtEveryScale) {
  // An unstable chain x1' = x2, x2' = x3, x3' = 2 x3 + u (controllable, observable from x1).
  const MatrixXd A = (MatrixXd(3, 3) << 0, 1, 0, 0, 0, 1, 0, 0, 2).finished();
  const MatrixXd B = (MatrixXd(3, 1) << 0, 0, 1).finished();
  const MatrixXd C = (MatrixXd(1, 3) << 1, 0, 0).finished();
  for (double s : kSpreads) {
    for (double sign : {1.0, -1.0}) {
      const Scaled m = in_units(sign * A, B, C, s);
      for (TimeDomain d : {TimeDomain::kContinuous, TimeDomain::kDiscrete}) {
        const StructureResult c = is_stabilizable(m.A, m.B, d);
        EXPECT_TRUE(c.holds) << "spread " << s << ": " << c.message;
        EXPECT_EQ(c.order, 3) << "spread " << s;
        const StructureResult o = is_detectable(m.A, m.C, d);
        EXPECT_TRUE(o.holds) << "spread " << s << ": " << o.message;
        EXPECT_EQ(o.order, 3) << "spread " << s;
      }
    }
  }
}

TEST(LinearSystems, IssueExamplesAreControllable) {
  // {A = [0 1; 0 +-a], B = [0; 1]}: the former PBH test, relative to ||[A B]||, called these uncontrollable.
  for (double a : {1e5, -1e5, 1e8, -1e8}) {
    const MatrixXd A = (MatrixXd(2, 2) << 0, 1, 0, a).finished();
    const MatrixXd B = (MatrixXd(2, 1) << 0, 1).finished();
    const StructureResult r = is_stabilizable(A, B, TimeDomain::kContinuous);
    EXPECT_TRUE(r.holds) << a << ": " << r.message;
    EXPECT_EQ(r.order, 2) << a;
    // Observed through either state with Q = I, and through x1 alone.
    EXPECT_TRUE(is_observable_on_boundary(A, MatrixXd::Identity(2, 2), TimeDomain::kContinuous, 1e-6).holds);
    EXPECT_EQ(is_detectable(A, (MatrixXd(1, 2) << 1, 0).finished(), TimeDomain::kContinuous).order, 2) << a;
  }
}

TEST(LinearSystems, UncontrollableUnstableModesRefusedAtEveryScale) {
  // x1' = x2, x2' = -x1 - x2 + u (controllable) and x3' = lambda x3, reached by no input and seen by no output.
  for (double lambda : {2.0, -3.0}) {
    const MatrixXd A = (MatrixXd(3, 3) << 0, 1, 0, -1, -1, 0, 0, 0, lambda).finished();
    const MatrixXd B = (MatrixXd(3, 1) << 0, 1, 0).finished();
    const MatrixXd C = (MatrixXd(1, 3) << 1, 0, 0).finished();
    for (double s : kSpreads) {
      const Scaled m = in_units(A, B, C, s);
      const StructureResult c = is_stabilizable(m.A, m.B, TimeDomain::kContinuous);
      const StructureResult o = is_detectable(m.A, m.C, TimeDomain::kContinuous);
      for (const StructureResult* r : {&c, &o}) {
        EXPECT_EQ(r->order, 2) << "spread " << s;
        ASSERT_EQ(r->hidden_eigenvalues.size(), 1) << "spread " << s;
        EXPECT_NEAR(r->hidden_eigenvalues(0).real(), lambda, kHiddenEigenvalueTol * std::abs(lambda)) << s;
        EXPECT_EQ(r->holds, lambda < 0) << "spread " << s << ": " << r->message;
      }
      if (lambda > 0) {
        EXPECT_NEAR(c.eigenvalue.real(), lambda, kHiddenEigenvalueTol * lambda) << "spread " << s;
        EXPECT_EQ(c.message.rfind("not stabilizable: (A, B) has the uncontrollable eigenvalue 2 ", 0), 0u) << c.message;
      }
    }
  }
}

TEST(LinearSystems, ResultsDoNotDependOnInputOrOutputUnits) {
  // Two inputs in units 1e8 apart, one of them reaching nothing: the same order as with unit inputs.
  const MatrixXd A = (MatrixXd(3, 3) << 0, 1, 0, 0, 0, 0, 0, 0, 1).finished();
  const MatrixXd B = (MatrixXd(3, 2) << 0, 0, 1e8, 0, 0, 0).finished();
  const StructureResult r = is_stabilizable(A, B, TimeDomain::kContinuous);
  EXPECT_EQ(r.order, 2);
  EXPECT_FALSE(r.holds);
  EXPECT_NEAR(std::abs(r.eigenvalue - 1.0), 0.0, 1e-15);
  const MatrixXd B2 = (MatrixXd(3, 2) << 0, 0, 1e8, 0, 0, 1e-8).finished();
  EXPECT_EQ(is_stabilizable(A, B2, TimeDomain::kContinuous).order, 3);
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
  EXPECT_THROW(is_stabilizable(MatrixXd::Identity(2, 2), MatrixXd::Ones(2, 1), TimeDomain::kDiscrete, NAN),
               InputError);
  EXPECT_STREQ(to_string(TimeDomain::kDiscrete), "discrete");
}

}  // namespace
}  // namespace mcv::verify
