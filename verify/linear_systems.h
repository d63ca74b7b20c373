#pragma once
// Spectra and structural tests of linear time-invariant systems x' = A x + B u, y = C x (continuous) or
// x+ = A x + B u (discrete).
//
// Every function validates its arguments (square A, matching sizes, finite entries) and throws mcv::InputError
// naming the argument ("B: expected 3 rows (the rows of A), found 2"); LAPACK and SLICOT failures throw
// mcv::NumericalError.

#include <Eigen/Dense>
#include <complex>
#include <string>

namespace mcv::verify {

// Which stability region applies: the open left half plane (continuous) or the open unit disc (discrete).
enum class TimeDomain { kContinuous, kDiscrete };
const char* to_string(TimeDomain d);  // "continuous", "discrete"

// Eigenvalues of the n x n matrix A (LAPACK dgeev, no vectors), in LAPACK's order; conjugate pairs adjacent.
Eigen::VectorXcd eigenvalues(const Eigen::Ref<const Eigen::MatrixXd>& A);

// max Re(lambda_i(A)): A is Hurwitz iff the abscissa is < 0.
double spectral_abscissa(const Eigen::Ref<const Eigen::MatrixXd>& A);
// max |lambda_i(A)|: A is Schur iff the radius is < 1.
double spectral_radius(const Eigen::Ref<const Eigen::MatrixXd>& A);

// Stability with a margin. value: the spectral abscissa (continuous) or radius (discrete) of A;
// margin: distance of the spectrum to the stability boundary, -abscissa or 1 - radius (negative when unstable);
// stable: margin > required_margin.
struct StabilityMargin {
  bool stable = false;
  double value = NAN;
  double margin = NAN;
};
StabilityMargin stability_margin(const Eigen::Ref<const Eigen::MatrixXd>& A, TimeDomain domain,
                                 double required_margin = 0.0);
// The same from precomputed eigenvalues (no argument checks beyond finiteness).
StabilityMargin stability_margin_of(const Eigen::VectorXcd& eigenvalues, TimeDomain domain,
                                    double required_margin = 0.0);

// Outcome of a structural test. The pair is balanced (SLICOT TB01ID: a diagonal state scaling that equalises
// the row and column norms of [A B], after scaling every column of B to unit norm) and reduced to the staircase
// (controllability) form by orthogonal similarity (SLICOT AB01ND): Z'AZ = [Ac *; 0 Ah], Z'B = [Bc; 0] with (Ac,
// Bc) controllable. Both steps leave the controllable subspace unchanged, and the staircase's rank decisions are
// relative to the balanced blocks, so the outcome does not depend on the units of the states or the inputs
// (a diagonal state scaling, any scaling of the inputs). The hidden modes are the eigenvalues of Ah (the
// uncontrollable ones; for the dual tests the unobservable ones). holds: no hidden mode lies in the region the
// test names; otherwise `eigenvalue` is the hidden mode furthest into it and `message` says so in words.
struct StructureResult {
  bool holds = true;
  Eigen::Index order = 0;                     // dimension of the controllable (observable) part, 0..n
  Eigen::VectorXcd hidden_eigenvalues;        // eigenvalues of Ah (n - order of them)
  std::complex<double> eigenvalue{NAN, NAN};  // the offending hidden mode (NaN when holds)
  std::string message;                        // empty when holds
};

// Rank tolerance of the staircase: a block whose estimated reciprocal condition number, or whose norm relative to
// the balanced ||B||_F, is below tol counts as rank deficient. 0 selects SLICOT's default n^2 eps: the orthogonal
// reduction is backward stable, so blocks at that level are indistinguishable from rounding, while anything above
// it is structure that the data carries (the former PBH test decided at 1e-8 of ||[A B]||, after computing the
// eigenvalues of A, and called {A = [0 1; 0 1e5], B = [0; 1]} uncontrollable).
constexpr double kStaircaseDefaultTol = 0.0;

// Slack of the decision whether a hidden mode lies on the stability boundary: it is counted there when
// |Re lambda| (or ||lambda| - 1|) is within sqrt(eps) * max(|lambda|, ||Ah||_F) plus n eps ||A_balanced||_F. The
// first term covers defective hidden modes, whose computed eigenvalues split by about sqrt(eps) of the block's
// scale; the second the rounding of Ah itself by the reduction. Both are relative: scaling A scales them too.
double hidden_mode_slack(std::complex<double> lambda, double hidden_norm, double balanced_norm, Eigen::Index n);

// (A, B) stabilizable: every uncontrollable mode lies in the open stability region (Re lambda < 0, continuous;
// |lambda| < 1, discrete), with the slack above counted against it. A n x n, B n x m (m >= 1); tol >= 0
// (0: SLICOT's default). order == n means (A, B) is controllable.
StructureResult is_stabilizable(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                const Eigen::Ref<const Eigen::MatrixXd>& B, TimeDomain domain,
                                double tol = kStaircaseDefaultTol);
// (C, A) detectable: the same for the unobservable modes, by the dual staircase of (A', C'). A n x n, C p x n
// (p >= 1). C may also be a positive semidefinite weight Q = C'C (same kernel). order == n means observable.
StructureResult is_detectable(const Eigen::Ref<const Eigen::MatrixXd>& A,
                              const Eigen::Ref<const Eigen::MatrixXd>& C, TimeDomain domain,
                              double tol = kStaircaseDefaultTol);

// No unobservable mode of (C, A) lies within `boundary_tol` (relative to |lambda| in continuous time, absolute in
// discrete time; plus the slack above) of the imaginary axis or unit circle: with stabilizability, what a Riccati
// equation with a semidefinite weight C'C needs for a stabilizing solution. Same conventions as is_detectable.
StructureResult is_observable_on_boundary(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                          const Eigen::Ref<const Eigen::MatrixXd>& C, TimeDomain domain,
                                          double boundary_tol, double tol = kStaircaseDefaultTol);

// "a + bi" with 6 significant digits, for messages.
std::string format_complex(std::complex<double> z);

}  // namespace mcv::verify
