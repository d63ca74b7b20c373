#pragma once
// Algebraic Riccati equations, the numerical core of the verifier.
//
// CARE: A'X + XA - (XB + S) R^{-1} (B'X + S') + Q = 0,           K = R^{-1} (B'X + S'),  u = -K x
// DARE: A'XA - X - (A'XB + S)(R + B'XB)^{-1}(B'XA + S') + Q = 0,  K = (R + B'XB)^{-1}(B'XA + S')
// Sizes: A n x n, B n x m, Q n x n symmetric, R m x m symmetric, S n x m (zero when absent).
// X is the stabilizing solution: A - BK Hurwitz (CARE) or Schur (DARE).
// Method: deflating subspace of the (extended) Hamiltonian / symplectic pencil by ordered QZ (LAPACK dgges /
// dgges3 with a selector, van Dooren's extended pencil so that R is never inverted in the DARE and may be
// singular), or Laub's ordered real Schur form (dgees with a selector) of the 2n x 2n Hamiltonian matrix (CARE,
// rcond(R) >= 1e-6) or of the inverse symplectic matrix (DARE, rcond(R) and rcond(A - B R^{-1} S') >= 1e-6; a
// result above the refinement floor n eps, or a failure, is redone on the extended pencil), with symplectic
// scaling, then Newton refinement (Kleinman for CARE, Hewer for DARE) kept only while it lowers the residual; after
// a Schur method its correction equations are solved on the Schur form already computed.
// Residuals are recomputed from X independently of the solve.

#include <Eigen/Dense>
#include <optional>
#include <string>

namespace mcv::verify {

enum class RiccatiKind { kContinuous, kDiscrete };

// Outcome of a solve. kSolved: X is the stabilizing solution; kNoStabilizingSolution: the problem has none, and
// `message` says why (not stabilizable, not detectable, pencil eigenvalues on or too close to the imaginary axis /
// unit circle, R + B'XB singular); kNumericalFailure: LAPACK failed or the result is not accurate.
enum class RiccatiStatus { kSolved, kNoStabilizingSolution, kNumericalFailure };
const char* to_string(RiccatiStatus s);  // "solved", "no_stabilizing_solution", "numerical_failure"

struct RiccatiOptions {
  // Symmetry of Q and R is checked to this relative tolerance (|M - M'| <= tol * max(1, |M|)).
  double symmetry_tol = 1e-10;
  // Pencil (and closed-loop) eigenvalues closer than this to the imaginary axis / unit circle mean no stabilizing
  // solution can be computed reliably. Continuous time: relative to the eigenvalue's modulus, or to 1% of the
  // spectral scale when it is smaller (riccati.cpp, kAxisFloorFraction); discrete time: absolute.
  double boundary_tol = 1e-10;
  // Newton refinement: at most this many steps, each kept only when it lowers the residual.
  int max_newton_steps = 10;
  // A solution whose relative residual exceeds this is reported as a numerical failure.
  double accept_residual_rel = 1e-6;
  bool balance = true;  // scale the pencil before QZ
};

struct RiccatiResult {
  RiccatiStatus status = RiccatiStatus::kNumericalFailure;
  std::string message;
  Eigen::MatrixXd X;                       // n x n, symmetric
  Eigen::MatrixXd K;                       // m x n, u = -K x
  double residual_abs = NAN;               // ||residual(X)||_F
  double residual_rel = NAN;               // residual_abs / (||Q||_F + ||A'X||_F + ... ) see riccati_residual
  Eigen::VectorXcd closed_loop_eigenvalues;  // eig(A - BK)
  double rcond = NAN;                      // reciprocal condition of the basis U1 (X = U2 U1^{-1})
  int newton_steps = 0;                    // refinement steps that were kept
};

// Validates shapes, finiteness, symmetry of Q and R, R positive definite for CARE (throws mcv::InputError naming
// the argument: "R: not positive definite (smallest eigenvalue -1e-3)"); solves; never throws on numerical
// outcomes. S may be empty (0 x 0) or n x m.
RiccatiResult solve_care(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B,
                         const Eigen::Ref<const Eigen::MatrixXd>& Q, const Eigen::Ref<const Eigen::MatrixXd>& R,
                         const Eigen::Ref<const Eigen::MatrixXd>& S = Eigen::MatrixXd(),
                         const RiccatiOptions& options = {});
RiccatiResult solve_dare(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B,
                         const Eigen::Ref<const Eigen::MatrixXd>& Q, const Eigen::Ref<const Eigen::MatrixXd>& R,
                         const Eigen::Ref<const Eigen::MatrixXd>& S = Eigen::MatrixXd(),
                         const RiccatiOptions& options = {});

// Residual of X for the given equation, computed directly from the definition above (no solver state).
// residual_rel = ||Res||_F / max(tiny, ||Q||_F + ||A'X + XA||_F + ||(XB+S)R^{-1}(B'X+S')||_F) for CARE and the
// analogous sum of term norms for DARE.
struct RiccatiResidual {
  double abs = NAN;
  double rel = NAN;
};
RiccatiResidual riccati_residual(RiccatiKind kind, const Eigen::Ref<const Eigen::MatrixXd>& A,
                                 const Eigen::Ref<const Eigen::MatrixXd>& B,
                                 const Eigen::Ref<const Eigen::MatrixXd>& Q,
                                 const Eigen::Ref<const Eigen::MatrixXd>& R,
                                 const Eigen::Ref<const Eigen::MatrixXd>& S,
                                 const Eigen::Ref<const Eigen::MatrixXd>& X);

}  // namespace mcv::verify
