#pragma once
// Spectra and structural tests of linear time-invariant systems x' = A x + B u, y = C x (continuous) or
// x+ = A x + B u (discrete).
//
// Every function validates its arguments (square A, matching sizes, finite entries) and throws mcv::InputError
// naming the argument ("B: expected 3 rows (the rows of A), found 2"); LAPACK failures throw mcv::NumericalError.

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

// Outcome of a Popov-Belevitch-Hautus test. holds: every eigenvalue lambda of A outside the open stability
// region (Re lambda >= 0, or |lambda| >= 1) passes the rank test; otherwise `eigenvalue` is the offending one with
// the smallest relative singular value `sigma_rel` of the PBH matrix, and `message` says so in words.
struct PbhResult {
  bool holds = true;
  std::complex<double> eigenvalue{NAN, NAN};  // the offending eigenvalue (NaN when holds)
  double sigma_rel = NAN;                     // sigma_min(PBH matrix) / max(1, ||[A B]||_F) at that eigenvalue
  std::string message;                        // empty when holds
};

// Default relative tolerance of the PBH rank tests: sigma_min([A - lambda I, B]) <= tol * max(1, ||[A B]||_F)
// counts as rank deficient. Rounding in the eigenvalues of A perturbs sigma_min by about eps * ||A|| (simple
// eigenvalues) to sqrt(eps) * ||A|| (defective ones), so 1e-8 separates rounding from genuine rank.
constexpr double kPbhTolerance = 1e-8;

// (A, B) stabilizable: rank [A - lambda I, B] = n for every eigenvalue lambda of A with Re lambda >= 0
// (continuous) or |lambda| >= 1 (discrete). A n x n, B n x m (m >= 1). tol > 0.
PbhResult is_stabilizable(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B,
                          TimeDomain domain, double tol = kPbhTolerance);
// (C, A) detectable: rank [A - lambda I; C] = n for every such lambda. A n x n, C p x n (p >= 1). C may also be a
// positive semidefinite weight Q = C'C (same kernel). tol > 0.
PbhResult is_detectable(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& C,
                        TimeDomain domain, double tol = kPbhTolerance);

// PBH observability test restricted to eigenvalues on or within `boundary_tol` (relative to max(1, |lambda|))
// of the stability boundary (imaginary axis or unit circle). holds: no such mode is unobservable, which with
// stabilizability is what a Riccati equation with a semidefinite weight C'C needs for a stabilizing solution.
// Same conventions as is_detectable.
PbhResult is_observable_on_boundary(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                         const Eigen::Ref<const Eigen::MatrixXd>& C, TimeDomain domain,
                                         double boundary_tol, double tol = kPbhTolerance);

// "a + bi" with 6 significant digits, for messages.
std::string format_complex(std::complex<double> z);

}  // namespace mcv::verify
