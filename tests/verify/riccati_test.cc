// CARE / DARE: properties on random stabilizable systems, closed forms, the cross term, singular R, and the failure
// paths with their messages.

#include "verify/riccati.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "tests/verify/random_matrices.h"
#include "core/error.h"
#include "core/rng.h"

namespace mcv::verify {
namespace {

using Eigen::MatrixXd;

// Relative residual on well-conditioned problems (the accuracy bar); the solver reaches a few eps.
constexpr double kWellConditionedResidual = 1e-12;
// Closed forms are matched to this relative error: the problems are well conditioned (condition numbers < 100).
constexpr double kClosedFormTol = 1e-13;
// Positive semidefiniteness allows rounding: lambda_min(X) >= -kPsdTol * ||X||_2.
constexpr double kPsdTol = 1e-12;

using test_util::randn;

// An independent residual (written out here, not the library's): CARE or DARE, Frobenius norm.
double residual_norm(RiccatiKind kind, const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R,
                     const MatrixXd& X) {
  if (kind == RiccatiKind::kContinuous)
    return (A.transpose() * X + X * A - X * B * R.inverse() * B.transpose() * X + Q).norm();
  const MatrixXd G = R + B.transpose() * X * B;
  return (A.transpose() * X * A - X - A.transpose() * X * B * G.inverse() * B.transpose() * X * A + Q).norm();
}

struct RandomCase {
  MatrixXd A, B, Q, R;
};

// Generic random (A, B) are controllable; Q and R are positive definite with condition numbers of order 10.
// Inputs are kept at m >= n / 4 beyond n = 8: with a few inputs and many random unstable modes the problem is
// ill conditioned (||X|| ~ 1e9 at n = 34, m = 2), which is not the class the residual bound is for.
RandomCase random_case(RiccatiKind kind, int n, int m, std::uint64_t seed) {
  Rng rng = sample_stream(seed, static_cast<std::uint64_t>(n * 1000 + m));
  RandomCase c;
  c.A = randn(rng, n, n) / std::sqrt(static_cast<double>(n));
  if (kind == RiccatiKind::kDiscrete) c.A *= 1.2;  // spectral radius about 1.2: unstable modes to stabilize
  c.B = randn(rng, n, m);
  const MatrixXd L = randn(rng, n, n) / std::sqrt(static_cast<double>(n));
  c.Q = MatrixXd::Identity(n, n) + L * L.transpose();
  const MatrixXd M = randn(rng, m, m) / std::sqrt(static_cast<double>(m));
  c.R = MatrixXd::Identity(m, m) + M * M.transpose();
  return c;
}

void expect_stabilizing_solution(RiccatiKind kind, const RandomCase& c, const RiccatiResult& r,
                                 const std::string& what) {
  ASSERT_EQ(r.status, RiccatiStatus::kSolved) << what << ": " << r.message;
  const Eigen::Index n = c.A.rows();
  ASSERT_EQ(r.X.rows(), n);
  ASSERT_EQ(r.K.rows(), c.B.cols());
  EXPECT_LE(r.residual_rel, kWellConditionedResidual) << what;
  EXPECT_EQ((r.X - r.X.transpose()).cwiseAbs().maxCoeff(), 0.0) << what << ": X is symmetrized";
  const double lmin = Eigen::SelfAdjointEigenSolver<MatrixXd>(r.X).eigenvalues()(0);
  EXPECT_GE(lmin, -kPsdTol * r.X.norm()) << what;
  // The independent residual agrees with the reported one to rounding.
  const double res = residual_norm(kind, c.A, c.B, c.Q, c.R, r.X);
  EXPECT_LE(res, 1e3 * kWellConditionedResidual * std::max(1.0, r.X.norm() * (1 + c.A.norm() * c.A.norm())))
      << what;
  // Closed loop from the reported K, eigenvalues computed here.
  const Eigen::VectorXcd ev = (c.A - c.B * r.K).eigenvalues();
  if (kind == RiccatiKind::kContinuous)
    EXPECT_LT(ev.real().maxCoeff(), 0.0) << what;
  else
    EXPECT_LT(ev.cwiseAbs().maxCoeff(), 1.0) << what;
  EXPECT_EQ(r.closed_loop_eigenvalues.size(), n);
  EXPECT_GT(r.rcond, 0.0);
}

TEST(RiccatiRandom, CareStabilizingSolutionsSizes1To60) {
  for (int n : {1, 2, 3, 5, 8, 13, 21, 34, 60}) {
    for (int m : {n <= 8 ? 1 : n / 4, std::max(1, n / 4), n}) {
      const RandomCase c = random_case(RiccatiKind::kContinuous, n, m, 20240611);
      expect_stabilizing_solution(RiccatiKind::kContinuous, c, solve_care(c.A, c.B, c.Q, c.R),
                                  "CARE n=" + std::to_string(n) + " m=" + std::to_string(m));
    }
  }
}

TEST(RiccatiRandom, DareStabilizingSolutionsSizes1To60) {
  for (int n : {1, 2, 3, 5, 8, 13, 21, 34, 60}) {
    for (int m : {n <= 8 ? 1 : n / 4, std::max(1, n / 4), n}) {
      const RandomCase c = random_case(RiccatiKind::kDiscrete, n, m, 20240612);
      expect_stabilizing_solution(RiccatiKind::kDiscrete, c, solve_dare(c.A, c.B, c.Q, c.R),
                                  "DARE n=" + std::to_string(n) + " m=" + std::to_string(m));
    }
  }
}

TEST(RiccatiRandom, ResidualMatchesIndependentFormula) {
  const RandomCase c = random_case(RiccatiKind::kContinuous, 6, 2, 7);
  const RiccatiResult r = solve_care(c.A, c.B, c.Q, c.R);
  ASSERT_EQ(r.status, RiccatiStatus::kSolved);
  const MatrixXd Xp = r.X + 1e-3 * MatrixXd::Identity(6, 6);  // a wrong X has a visible residual
  const RiccatiResidual res = riccati_residual(RiccatiKind::kContinuous, c.A, c.B, c.Q, c.R, MatrixXd(), Xp);
  // Two evaluations of the same sum differ by rounding of its terms, not of the (smaller) result: the tolerance
  // is relative to the sum of the term norms, the denominator of residual_rel (res.abs / res.rel).
  const double term_norms = res.abs / res.rel;
  EXPECT_NEAR(res.abs, residual_norm(RiccatiKind::kContinuous, c.A, c.B, c.Q, c.R, Xp), 1e-13 * term_norms);
  EXPECT_GT(res.rel, 1e-6);
}

TEST(RiccatiClosedForm, DoubleIntegratorGain) {
  const MatrixXd A = (MatrixXd(2, 2) << 0, 1, 0, 0).finished();
  const MatrixXd B = (MatrixXd(2, 1) << 0, 1).finished();
  const RiccatiResult r = solve_care(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
  ASSERT_EQ(r.status, RiccatiStatus::kSolved) << r.message;
  EXPECT_NEAR(r.K(0, 0), 1.0, kClosedFormTol);
  EXPECT_NEAR(r.K(0, 1), std::sqrt(3.0), kClosedFormTol);
  const MatrixXd X = (MatrixXd(2, 2) << std::sqrt(3.0), 1, 1, std::sqrt(3.0)).finished();
  EXPECT_LE((r.X - X).norm(), kClosedFormTol * X.norm());
}

TEST(RiccatiClosedForm, ScalarCare) {
  // 2 a x - b^2 x^2 / r + q = 0, stabilizing root x = r (a + sqrt(a^2 + b^2 q / r)) / b^2.
  for (double a : {-3.0, 0.0, 0.5, 4.0}) {
    const double b = 2.0, q = 3.0, r = 0.5;
    const double x = r * (a + std::sqrt(a * a + b * b * q / r)) / (b * b);
    const RiccatiResult res = solve_care(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b),
                                         MatrixXd::Constant(1, 1, q), MatrixXd::Constant(1, 1, r));
    ASSERT_EQ(res.status, RiccatiStatus::kSolved) << res.message;
    EXPECT_NEAR(res.X(0, 0), x, kClosedFormTol * x) << "a=" << a;
    EXPECT_NEAR(res.K(0, 0), b * x / r, kClosedFormTol * b * x / r);
  }
}

TEST(RiccatiClosedForm, ScalarDare) {
  // b^2 x^2 - ((a^2 - 1) r + q b^2) x - q r = 0, positive root.
  for (double a : {0.0, 0.5, 1.0, 2.5}) {
    const double b = 0.7, q = 2.0, r = 1.5;
    const double p = (a * a - 1) * r + q * b * b;
    const double x = (p + std::sqrt(p * p + 4 * b * b * q * r)) / (2 * b * b);
    const RiccatiResult res = solve_dare(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b),
                                         MatrixXd::Constant(1, 1, q), MatrixXd::Constant(1, 1, r));
    ASSERT_EQ(res.status, RiccatiStatus::kSolved) << res.message;
    EXPECT_NEAR(res.X(0, 0), x, kClosedFormTol * x) << "a=" << a;
    EXPECT_NEAR(res.K(0, 0), a * b * x / (r + b * b * x), kClosedFormTol);
  }
}

// With S, the equation is the S-free one for A - B R^{-1} S' and Q - S R^{-1} S'; X is the same and
// K = K~ + R^{-1} S'.
TEST(RiccatiCrossTerm, EqualsTransformedProblem) {
  for (RiccatiKind kind : {RiccatiKind::kContinuous, RiccatiKind::kDiscrete}) {
    const RandomCase c = random_case(kind, 7, 3, 99);
    Rng rng(5);
    const MatrixXd S = 0.2 * randn(rng, 7, 3);
    const MatrixXd RinvSt = c.R.llt().solve(S.transpose());
    const MatrixXd At = c.A - c.B * RinvSt, Qt = c.Q - S * RinvSt;
    ASSERT_GT(Eigen::SelfAdjointEigenSolver<MatrixXd>(Qt).eigenvalues()(0), 0.0);
    const bool care = kind == RiccatiKind::kContinuous;
    const RiccatiResult with = care ? solve_care(c.A, c.B, c.Q, c.R, S) : solve_dare(c.A, c.B, c.Q, c.R, S);
    const RiccatiResult without = care ? solve_care(At, c.B, Qt, c.R) : solve_dare(At, c.B, Qt, c.R);
    ASSERT_EQ(with.status, RiccatiStatus::kSolved) << with.message;
    ASSERT_EQ(without.status, RiccatiStatus::kSolved) << without.message;
    EXPECT_LE(with.residual_rel, kWellConditionedResidual);
    EXPECT_LE((with.X - without.X).norm(), 1e-11 * without.X.norm());
    EXPECT_LE((with.K - (without.K + RinvSt)).norm(), 1e-11 * with.K.norm());
  }
}

// DAREX 3 (Benner, Laub, Mehrmann 1995): R = 0, yet R + B'XB = 1 at X = I.
TEST(RiccatiSingularR, DareWithZeroR) {
  const MatrixXd A = (MatrixXd(2, 2) << 2, -1, 1, 0).finished();
  const MatrixXd B = (MatrixXd(2, 1) << 1, 0).finished();
  const MatrixXd Q = (MatrixXd(2, 2) << 0, 0, 0, 1).finished();
  const RiccatiResult r = solve_dare(A, B, Q, MatrixXd::Zero(1, 1));
  ASSERT_EQ(r.status, RiccatiStatus::kSolved) << r.message;
  EXPECT_LE((r.X - MatrixXd::Identity(2, 2)).norm(), 1e-13);
  EXPECT_LE(r.residual_rel, kWellConditionedResidual);
  EXPECT_LT(r.closed_loop_eigenvalues.cwiseAbs().maxCoeff(), 1.0);
}

TEST(RiccatiSingularR, CareWithIllConditionedRUsesExtendedPencil) {
  // CAREX 8 style: R nearly singular (cond ~ 4e8); still accurate.
  const MatrixXd A = (MatrixXd(2, 2) << -0.1, 0, 0, -0.02).finished();
  const MatrixXd B = (MatrixXd(2, 2) << 0.1, 0, 0.001, 0.01).finished();
  const MatrixXd R = (MatrixXd(2, 2) << 1 + 1e-8, 1, 1, 1).finished();
  const MatrixXd Q = (MatrixXd(2, 2) << 100, 1000, 1000, 10000).finished();
  const RiccatiResult r = solve_care(A, B, Q, R);
  ASSERT_EQ(r.status, RiccatiStatus::kSolved) << r.message;
  EXPECT_NE(r.message.find("extended"), std::string::npos) << r.message;
  EXPECT_LE(r.residual_rel, 1e-10);
}

// The DARE has two subspace methods: Laub's Schur method on the symplectic matrix when A (and R) are well
// conditioned, which forms A^{-1}, and the extended pencil otherwise, which inverts neither.
TEST(RiccatiPaths, DareChoosesSymplecticMatrixOrExtendedPencilByConditionOfA) {
  const RandomCase c = random_case(RiccatiKind::kDiscrete, 12, 3, 99);
  const RiccatiResult fast = solve_dare(c.A, c.B, c.Q, c.R);
  ASSERT_EQ(fast.status, RiccatiStatus::kSolved) << fast.message;
  EXPECT_NE(fast.message.find("symplectic matrix"), std::string::npos) << fast.message;
  EXPECT_LE(fast.residual_rel, kWellConditionedResidual);
  // A with a zero eigenvalue (a deadbeat mode): A^{-1} does not exist, the pencil takes over.
  MatrixXd As = c.A;
  As.col(0).setZero();
  const RiccatiResult pencil = solve_dare(As, c.B, c.Q, c.R);
  ASSERT_EQ(pencil.status, RiccatiStatus::kSolved) << pencil.message;
  EXPECT_NE(pencil.message.find("extended symplectic pencil"), std::string::npos) << pencil.message;
  EXPECT_LE(pencil.residual_rel, kWellConditionedResidual);
  // cond(A) ~ 1e5, inside the symplectic matrix's range: the digits lost in forming A^{-1} are recovered by the
  // refinement, the residual is that of a well-conditioned problem.
  MatrixXd Ae = As;
  Ae(0, 0) = 1e-5;
  const RiccatiResult near = solve_dare(Ae, c.B, c.Q, c.R);
  ASSERT_EQ(near.status, RiccatiStatus::kSolved) << near.message;
  EXPECT_NE(near.message.find("symplectic matrix"), std::string::npos) << near.message;
  EXPECT_LE(near.residual_rel, kWellConditionedResidual);
}

TEST(RiccatiFailure, NotStabilizable) {
  const MatrixXd A = (MatrixXd(2, 2) << 1, 0, 0, -1).finished();
  const MatrixXd B = (MatrixXd(2, 1) << 0, 1).finished();
  for (RiccatiKind kind : {RiccatiKind::kContinuous, RiccatiKind::kDiscrete}) {
    const MatrixXd Ak = kind == RiccatiKind::kContinuous ? A : MatrixXd(2.0 * A);
    const RiccatiResult r = kind == RiccatiKind::kContinuous
                                ? solve_care(Ak, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1))
                                : solve_dare(Ak, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
    EXPECT_EQ(r.status, RiccatiStatus::kNoStabilizingSolution);
    const std::string expected = kind == RiccatiKind::kContinuous
                                     ? "not stabilizable: (A, B) has the uncontrollable eigenvalue 1 with Re >= 0"
                                     : "not stabilizable: (A, B) has the uncontrollable eigenvalue 2 with |lambda| >= 1";
    EXPECT_EQ(r.message, expected);
  }
}

TEST(RiccatiFailure, UndetectableModeOnTheAxis) {
  // An undamped oscillator the weight does not see: Hamiltonian eigenvalues +-i on the imaginary axis.
  const MatrixXd A = (MatrixXd(3, 3) << 0, 1, 0, -1, 0, 0, 0, 0, -1).finished();
  const MatrixXd B = (MatrixXd(3, 1) << 0, 1, 1).finished();
  const MatrixXd Q = (MatrixXd(3, 3) << 0, 0, 0, 0, 0, 0, 0, 0, 1).finished();
  const RiccatiResult r = solve_care(A, B, Q, MatrixXd::Identity(1, 1));
  EXPECT_EQ(r.status, RiccatiStatus::kNoStabilizingSolution);
  EXPECT_EQ(r.message.rfind("not detectable: (Q, A) has the unobservable eigenvalue ", 0), 0u) << r.message;
  EXPECT_NE(r.message.find("on the imaginary axis"), std::string::npos) << r.message;
  // Discrete analogue: a rotation (|lambda| = 1) invisible to Q.
  const double c = std::cos(0.3), s = std::sin(0.3);
  const MatrixXd Ad = (MatrixXd(3, 3) << c, -s, 0, s, c, 0, 0, 0, 0.5).finished();
  const RiccatiResult rd = solve_dare(Ad, B, Q, MatrixXd::Identity(1, 1));
  EXPECT_EQ(rd.status, RiccatiStatus::kNoStabilizingSolution);
  EXPECT_NE(rd.message.find("on the unit circle"), std::string::npos) << rd.message;
}

template <typename F>
std::string input_error(F f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

TEST(RiccatiFailure, InvalidArgumentsNameTheArgument) {
  const MatrixXd A = MatrixXd::Identity(2, 2), B = MatrixXd::Ones(2, 1), Q = MatrixXd::Identity(2, 2);
  const MatrixXd R = MatrixXd::Identity(1, 1);
  EXPECT_EQ(input_error([&] { solve_care(A, B, Q, -R); }),
            "R: not positive definite (smallest eigenvalue -1); the continuous-time equation needs R > 0");
  const MatrixXd Qn = (MatrixXd(2, 2) << 1, 0.5, 0, 1).finished();
  EXPECT_EQ(input_error([&] { solve_care(A, B, Qn, R); }),
            "Q: not symmetric (max |Q - Q'| = 0.5 exceeds 1e-10 * max(1, max |Q|))");
  EXPECT_EQ(input_error([&] { solve_dare(A, MatrixXd::Ones(3, 1), Q, R); }),
            "B: expected 2 rows (the rows of A) and at least one column, found 3 x 1");
  EXPECT_EQ(input_error([&] { solve_care(A, B, Q, MatrixXd::Identity(2, 2)); }),
            "R: expected 1 x 1 (the columns of B), found 2 x 2");
  EXPECT_EQ(input_error([&] { solve_care(MatrixXd::Ones(2, 3), B, Q, R); }),
            "A: expected a non-empty square matrix, found 2 x 3");
  EXPECT_EQ(input_error([&] { solve_care(A, B, Q, R, MatrixXd::Ones(1, 1)); }),
            "S: expected 2 x 1 (the shape of B) or empty, found 1 x 1");
  MatrixXd An = A;
  An(1, 0) = NAN;
  EXPECT_EQ(input_error([&] { solve_dare(An, B, Q, R); }), "A: entries must be finite (found NaN at [1][0])");
}

TEST(RiccatiStatus, Names) {
  EXPECT_STREQ(to_string(RiccatiStatus::kSolved), "solved");
  EXPECT_STREQ(to_string(RiccatiStatus::kNoStabilizingSolution), "no_stabilizing_solution");
  EXPECT_STREQ(to_string(RiccatiStatus::kNumericalFailure), "numerical_failure");
}

}  // namespace
}  // namespace mcv::verify
