#include "verify/riccati.h"

#include <lapacke.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <vector>

#include "core/error.h"
#include "core/interrupt.h"
#include "verify/linear_systems.h"
#include "verify/lyapunov.h"

namespace mcv::verify {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Ref = Eigen::Ref<const Eigen::MatrixXd>;

constexpr double kEps = std::numeric_limits<double>::epsilon();
// Below this reciprocal condition of R the CARE is solved on the extended (2n + m) pencil, which never forms
// B R^{-1} B' (forming it loses about log10(1/rcond) digits); above it Laub's Schur method on the 2n x 2n
// Hamiltonian matrix is as accurate and about twice as fast as QZ.
constexpr double kSchurMinRcondR = 1e-6;
// DARE: the Schur method on the 2n x 2n symplectic matrix forms A~^{-1} (A~ = A - B R^{-1} S'), which costs up to
// log10(1/rcond) digits in the initial X; from this reciprocal condition on, Hewer's refinement recovers them (the
// result is checked against the refinement floor, and the extended pencil settles the case otherwise).
constexpr double kSymplecticMinRcondA = 1e-6;
// Newton refinement is skipped once the relative residual is at rounding level, and stops after a kept step that
// gained less than kNewtonMinGain: the iterate has then reached the floor of the residual evaluation (about
// eps * sqrt(n) for the CARE, lower for the DARE whose denominator holds ||X||), and further Lyapunov solves (each
// about an eighth of the subspace computation) would only trade rounding noise.
constexpr double kNewtonTarget = kEps;
constexpr double kNewtonMinGain = 4.0;
// After a kept step, refinement also stops once the relative residual is within the first-order rounding bound
// of its own evaluation: the residual chains two length-n inner products (X B, then (XB + S) K), whose computed
// value carries an error up to gamma_2n = 2n u = n eps relative to the term norms in the denominator; below
// n eps a further step (a Schur form and a Lyapunov solve, 15-20% of the solve) cannot be told from rounding
// noise. The first step is still always taken above kNewtonTarget, so one step of quadratic convergence is never
// lost (one step already brings every benchmark case below SciPy's and SLICOT's residuals).
double newton_floor(Index n) { return static_cast<double>(n) * kEps; }
// Refinement after a Schur method: within this factor of the floor a further step gains rounding only, and the
// cheap Schur-form correction (SchurCorrection below) is as good as an exact Newton step there.
constexpr double kSchurStepFloorFactor = 10.0;
// Relative tolerance that decides, in the failure diagnosis only, whether a mode lies on the stability boundary:
// computed eigenvalues of defective boundary modes sit up to about sqrt(eps) away from it.
constexpr double kDiagnosisBoundaryTol = 1e-6;
// Pencil order from which dgges3 replaces dgges (measured crossover on this machine between 64 and 128).
constexpr lapack_int kQz3MinOrder = 128;

std::string fmt(const char* format, double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, x);
  return buf;
}

std::string dims(Index r, Index c) { return std::to_string(r) + " x " + std::to_string(c); }

void require_finite(const Ref& M, const char* name) {
  for (Index j = 0; j < M.cols(); ++j)
    for (Index i = 0; i < M.rows(); ++i)
      if (!std::isfinite(M(i, j)))
        throw InputError(std::string(name) + ": entries must be finite (found " +
                         (std::isnan(M(i, j)) ? "NaN" : "Inf") + " at [" + std::to_string(i) + "][" +
                         std::to_string(j) + "])");
}

void require_symmetric(const Ref& M, const char* name, double tol) {
  const double asym = (M - M.transpose()).cwiseAbs().maxCoeff();
  const double bound = tol * std::max(1.0, M.cwiseAbs().maxCoeff());
  if (asym > bound)
    throw InputError(std::string(name) + ": not symmetric (max |" + name + " - " + name + "'| = " +
                     fmt("%.3g", asym) + " exceeds " + fmt("%.3g", tol) + " * max(1, max |" + name + "|))");
}

void validate(RiccatiKind kind, const Ref& A, const Ref& B, const Ref& Q, const Ref& R, const Ref& S,
              const RiccatiOptions& o) {
  require(std::isfinite(o.symmetry_tol) && o.symmetry_tol >= 0, "options.symmetry_tol: expected a finite value >= 0");
  require(std::isfinite(o.boundary_tol) && o.boundary_tol >= 0, "options.boundary_tol: expected a finite value >= 0");
  require(o.max_newton_steps >= 0, "options.max_newton_steps: expected a value >= 0");
  require(o.accept_residual_rel > 0, "options.accept_residual_rel: expected a positive value");
  const Index n = A.rows();
  require(n >= 1 && A.cols() == n, "A: expected a non-empty square matrix, found " + dims(A.rows(), A.cols()));
  require(B.rows() == n && B.cols() >= 1, "B: expected " + std::to_string(n) +
                                              " rows (the rows of A) and at least one column, found " +
                                              dims(B.rows(), B.cols()));
  const Index m = B.cols();
  require(Q.rows() == n && Q.cols() == n,
          "Q: expected " + dims(n, n) + " (the size of A), found " + dims(Q.rows(), Q.cols()));
  require(R.rows() == m && R.cols() == m,
          "R: expected " + dims(m, m) + " (the columns of B), found " + dims(R.rows(), R.cols()));
  require(S.size() == 0 || (S.rows() == n && S.cols() == m),
          "S: expected " + dims(n, m) + " (the shape of B) or empty, found " + dims(S.rows(), S.cols()));
  require_finite(A, "A");
  require_finite(B, "B");
  require_finite(Q, "Q");
  require_finite(R, "R");
  require_finite(S, "S");
  require_symmetric(Q, "Q", o.symmetry_tol);
  require_symmetric(R, "R", o.symmetry_tol);
  if (kind == RiccatiKind::kContinuous) {
    const MatrixXd Rs = 0.5 * (R + R.transpose());
    Eigen::LLT<MatrixXd> llt(Rs);
    if (llt.info() != Eigen::Success) {
      const double lmin = Eigen::SelfAdjointEigenSolver<MatrixXd>(Rs, Eigen::EigenvaluesOnly).eigenvalues()(0);
      throw InputError("R: not positive definite (smallest eigenvalue " + fmt("%.3g", lmin) +
                       "); the continuous-time equation needs R > 0");
    }
  }
}

// The problem in a fixed form: symmetric parts of Q and R, S explicit (zero when absent).
struct Problem {
  RiccatiKind kind;
  MatrixXd A, B, Q, R, S;
  bool has_S = false;
  Index n = 0, m = 0;
};

Problem make_problem(RiccatiKind kind, const Ref& A, const Ref& B, const Ref& Q, const Ref& R, const Ref& S) {
  Problem p;
  p.kind = kind;
  p.n = A.rows();
  p.m = B.cols();
  p.A = A;
  p.B = B;
  p.Q = 0.5 * (Q + Q.transpose());
  p.R = 0.5 * (R + R.transpose());
  p.has_S = S.size() != 0 && S.cwiseAbs().maxCoeff() > 0;
  p.S = p.has_S ? MatrixXd(S) : MatrixXd::Zero(p.n, p.m);
  return p;
}

// Residual of X with the gain and closed loop it implies. res is the residual matrix (not symmetrized).
struct Evaluation {
  RiccatiResidual norms;
  MatrixXd res, K, Ac;
};

Evaluation evaluate(const Problem& p, const MatrixXd& X) {
  Evaluation e;
  const double tiny = std::numeric_limits<double>::min();
  if (p.kind == RiccatiKind::kContinuous) {
    MatrixXd N = X * p.B;  // XB + S
    if (p.has_S) N += p.S;
    Eigen::LDLT<MatrixXd> ldlt(p.R);
    e.K = ldlt.solve(N.transpose());
    const MatrixXd quad = N * e.K;
    MatrixXd lin = p.A.transpose() * X;
    lin += lin.transpose().eval();
    e.res = lin - quad + p.Q;
    e.norms.abs = e.res.norm();
    e.norms.rel = e.norms.abs / std::max(tiny, p.Q.norm() + lin.norm() + quad.norm());
  } else {
    const MatrixXd XA = X * p.A, XB = X * p.B;
    MatrixXd N = p.A.transpose() * XB;  // A'XB + S
    if (p.has_S) N += p.S;
    const MatrixXd Rbar = p.R + p.B.transpose() * XB;
    e.K = Rbar.partialPivLu().solve(N.transpose());
    const MatrixXd quad = N * e.K;
    const MatrixXd AXA = p.A.transpose() * XA;
    e.res = AXA - X - quad + p.Q;
    e.norms.abs = e.res.norm();
    e.norms.rel = e.norms.abs / std::max(tiny, p.Q.norm() + AXA.norm() + X.norm() + quad.norm());
  }
  if (!std::isfinite(e.norms.abs)) e.norms = {NAN, NAN};
  e.Ac = p.A - p.B * e.K;
  return e;
}

TimeDomain domain_of(RiccatiKind k) {
  return k == RiccatiKind::kContinuous ? TimeDomain::kContinuous : TimeDomain::kDiscrete;
}

// Structural reason why no stabilizing solution exists, or "" when none is found.
std::string diagnose(const Problem& p) {
  const TimeDomain d = domain_of(p.kind);
  const StructureResult stab = is_stabilizable(p.A, p.B, d);
  if (!stab.holds)
    return "not stabilizable: (A, B) has the uncontrollable eigenvalue " + format_complex(stab.eigenvalue) +
           (d == TimeDomain::kContinuous ? " with Re >= 0" : " with |lambda| >= 1");
  // With the cross term the weight is Q - S R^{-1} S' on A - B R^{-1} S' (needs R invertible).
  MatrixXd At = p.A, Qt = p.Q;
  if (p.has_S) {
    Eigen::FullPivLU<MatrixXd> lu(p.R);
    if (!lu.isInvertible()) return "";
    const MatrixXd RinvSt = lu.solve(p.S.transpose());
    At -= p.B * RinvSt;
    Qt -= p.S * RinvSt;
  }
  if (Qt.cwiseAbs().maxCoeff() == 0) Qt = MatrixXd::Zero(1, p.n);
  const StructureResult obs = is_observable_on_boundary(At, Qt, d, kDiagnosisBoundaryTol);
  if (!obs.holds)
    return "not detectable: (Q, A) has the unobservable eigenvalue " + format_complex(obs.eigenvalue) +
           (d == TimeDomain::kContinuous ? " on the imaginary axis" : " on the unit circle");
  return "";
}

// Symplectic diagonal scaling (the balancing of Benner / SciPy): dgebal on |H| + |J| gives a diagonal D;
// the exponent sigma_i = round((log2 d_i - log2 d_{n+i}) / 2) scales state and costate oppositely, so the scaled
// pencil stays Hamiltonian / symplectic and X is recovered as 2^{-sigma} Y 2^{-sigma}. Returns the full scale
// vector (2n [+ m]) applied as H <- D^{-1} H D.
Eigen::VectorXd symplectic_scaling(const MatrixXd& H, const MatrixXd* J, Index n, bool balance) {
  const lapack_int N = static_cast<lapack_int>(H.rows());
  if (!balance) return Eigen::VectorXd::Ones(N);
  MatrixXd M = H.cwiseAbs();
  if (J) M += J->cwiseAbs();
  M.diagonal().setZero();
  Eigen::VectorXd d(N);
  lapack_int ilo = 0, ihi = 0;
  if (LAPACKE_dgebal_work(LAPACK_COL_MAJOR, 'S', N, M.data(), N, &ilo, &ihi, d.data()) != 0) d.setOnes();
  for (Index i = 0; i < n; ++i) {
    const double s = std::round((std::log2(d(i)) - std::log2(d(n + i))) / 2);
    d(i) = std::ldexp(1.0, static_cast<int>(s));
    d(n + i) = 1.0 / d(i);
  }
  return d;
}

void apply_scaling(const Eigen::VectorXd& d, MatrixXd* H) {
  for (Index j = 0; j < H->cols(); ++j)
    for (Index i = 0; i < H->rows(); ++i) (*H)(i, j) *= d(j) / d(i);
}

extern "C" lapack_logical select_lhp(const double* wr, const double*) { return *wr < 0; }
extern "C" lapack_logical select_lhp_pencil(const double* ar, const double*, const double* beta) {
  return *beta != 0 && *ar != 0 && ((*ar < 0) != (*beta < 0));
}
extern "C" lapack_logical select_outside_unit_circle(const double* ar, const double* ai, const double* beta) {
  return std::hypot(*ar, *ai) > std::abs(*beta);
}

// Outcome of the subspace stage: the scaled basis Z (its first n columns span the stable deflating subspace of
// the scaled pencil), the scaling, and the eigenvalue bookkeeping.
struct Subspace {
  MatrixXd Z;
  Eigen::VectorXd scale;  // first 2n entries of the symplectic scaling
  lapack_int sdim = 0;
  lapack_int info = 0;
  Eigen::VectorXd ar, ai, beta;  // eigenvalues (ar + i ai) / beta; beta = 1 for the Schur method
  const char* method = "";
  bool schur = false;  // dgees (real Schur form of a matrix) rather than dgges (QZ): decides the meaning of info
  MatrixXd T;          // Schur methods: the real Schur form of the scaled matrix (leading n x n block selected)
};

// The ordered real Schur form of the 2n x 2n matrix H after symplectic scaling, the eigenvalues `select` picks
// first (dgees with a selector; LAPACK's reordering, never a hand-rolled one). beta = 1 (ordinary eigenvalues).
Subspace ordered_schur(MatrixXd H, Index n, bool balance, LAPACK_D_SELECT2 select, const char* method) {
  Subspace s;
  s.method = method;
  s.schur = true;
  const Eigen::VectorXd d = symplectic_scaling(H, nullptr, n, balance);
  apply_scaling(d, &H);
  s.scale = d;
  const lapack_int N = static_cast<lapack_int>(2 * n);
  s.Z.resize(N, N);
  s.ar.resize(N);
  s.ai.resize(N);
  s.beta = Eigen::VectorXd::Ones(N);
  std::vector<lapack_logical> bwork(N);
  double query = 0;
  LAPACKE_dgees_work(LAPACK_COL_MAJOR, 'V', 'S', select, N, H.data(), N, &s.sdim, s.ar.data(), s.ai.data(),
                     s.Z.data(), N, &query, -1, bwork.data());
  std::vector<double> work(std::max<lapack_int>(3 * N, static_cast<lapack_int>(query)));
  s.info = LAPACKE_dgees_work(LAPACK_COL_MAJOR, 'V', 'S', select, N, H.data(), N, &s.sdim, s.ar.data(), s.ai.data(),
                              s.Z.data(), N, work.data(), static_cast<lapack_int>(work.size()), bwork.data());
  s.T = std::move(H);
  return s;
}

// Laub's method: ordered real Schur form of H = [A~ -G; -Q~ -A~'] (CARE, R well conditioned).
Subspace care_schur(const Problem& p, const Eigen::LLT<MatrixXd>& llt, bool balance) {
  const Index n = p.n;
  MatrixXd At = p.A, Qt = p.Q;
  const MatrixXd RinvBt = llt.solve(p.B.transpose());
  if (p.has_S) {
    const MatrixXd RinvSt = llt.solve(p.S.transpose());
    At.noalias() -= p.B * RinvSt;
    Qt.noalias() -= p.S * RinvSt;
  }
  MatrixXd H(2 * n, 2 * n);
  H.topLeftCorner(n, n) = At;
  H.topRightCorner(n, n).noalias() = -p.B * RinvBt;
  H.bottomLeftCorner(n, n) = -Qt;
  H.bottomRightCorner(n, n) = -At.transpose();
  return ordered_schur(std::move(H), n, balance, select_lhp, "Schur method on the Hamiltonian matrix");
}

extern "C" lapack_logical select_outside_unit_disc(const double* wr, const double* wi) {
  return std::hypot(*wr, *wi) > 1;
}

// Laub's method for the DARE (A~ = A - B R^{-1} S' and R well conditioned): ordered real Schur form of the
// 2n x 2n symplectic matrix in its inverse form, S^{-1} = [A~^{-1}, A~^{-1} G; Q~ A~^{-1}, A~' + Q~ A~^{-1} G] with
// G = B R^{-1} B' and Q~ = Q - S R^{-1} S', the inverse of the pencil matrix [I G; 0 A~']^{-1} [A~ 0; -Q~ I]. Its
// unstable invariant subspace (|mu| > 1) is the stable one of the pencil (lambda = 1 / mu), the graph of X. In
// the inverse form QR leaves the wanted eigenvalues on top, as QZ does for the reversed pencil below; in the
// forward form they end up at the bottom and dtrsen moves each one (callgrind, DARE n = 32: dtrsen 14% of the
// instructions in the forward form, < 0.1% in the inverse form). dgees costs 35-55% of dgges on the same order.
Subspace dare_schur(const Problem& p, const Eigen::LLT<MatrixXd>& llt, const MatrixXd& At, const MatrixXd& Qt,
                    const Eigen::PartialPivLU<MatrixXd>& lu, bool balance) {
  const Index n = p.n;
  MatrixXd rhs(n, 2 * n);
  rhs.leftCols(n).setIdentity();
  rhs.rightCols(n).noalias() = p.B * llt.solve(p.B.transpose());
  const MatrixXd W = lu.solve(rhs);  // [A~^{-1}, A~^{-1} G]
  MatrixXd H(2 * n, 2 * n);
  H.topRows(n) = W;
  H.bottomRows(n).noalias() = Qt * W;
  H.bottomRightCorner(n, n) += At.transpose();
  Subspace s =
      ordered_schur(std::move(H), n, balance, select_outside_unit_disc, "Schur method on the symplectic matrix");
  const Index N = 2 * n;
  // Back to lambda = 1 / mu = (ar - i ai) / |mu|^2 in the (ar + i ai) / beta convention.
  for (Index i = 0; i < N; ++i) {
    s.beta(i) = s.ar(i) * s.ar(i) + s.ai(i) * s.ai(i);
    s.ai(i) = -s.ai(i);
  }
  return s;
}

// Van Dooren's extended pencil, compressed to 2n x 2n by a QR factorization of its last m columns, then ordered
// QZ with only the right Schur vectors accumulated. Pencils of order >= kQz3MinOrder use dgges3 (blocked
// Hessenberg-triangular reduction and the multishift QZ of LAPACK >= 3.10: 2x faster at order 512), smaller ones
// dgges, whose unblocked code has less overhead there.
// CARE: [A 0 B; -Q -A' -S; S' B' R] - s diag(I, I, 0). DARE: [A 0 B; -Q I -S; S' 0 R] - s [I 0 0; 0 A' 0; 0 -B' 0].
// R is never inverted, so a singular R (DARE) is fine as long as the pencil is regular.
Subspace extended_pencil_qz(const Problem& p, bool balance) {
  const Index n = p.n, m = p.m, N = 2 * n + m;
  const bool care = p.kind == RiccatiKind::kContinuous;
  MatrixXd H = MatrixXd::Zero(N, N), J = MatrixXd::Zero(N, N);
  H.block(0, 0, n, n) = p.A;
  H.block(0, 2 * n, n, m) = p.B;
  H.block(n, 0, n, n) = -p.Q;
  H.block(n, 2 * n, n, m) = -p.S;
  H.block(2 * n, 0, m, n) = p.S.transpose();
  H.block(2 * n, 2 * n, m, m) = p.R;
  J.block(0, 0, n, n).setIdentity();
  if (care) {
    H.block(n, n, n, n) = -p.A.transpose();
    H.block(2 * n, n, m, n) = p.B.transpose();
    J.block(n, n, n, n).setIdentity();
  } else {
    H.block(n, n, n, n).setIdentity();
    J.block(n, n, n, n) = p.A.transpose();
    J.block(2 * n, n, m, n) = -p.B.transpose();
  }
  Subspace s;
  s.method = care ? "QZ on the extended Hamiltonian pencil" : "QZ on the extended symplectic pencil";
  const Eigen::VectorXd d = symplectic_scaling(H, &J, n, balance);
  apply_scaling(d, &H);
  apply_scaling(d, &J);
  s.scale = d.head(2 * n);

  // Compress: H(:, 2n:) = Qr R; the last 2n rows of Qr' [H J](:, :2n) form the 2n x 2n pencil.
  const lapack_int Ni = static_cast<lapack_int>(N), mi = static_cast<lapack_int>(m), n2 = static_cast<lapack_int>(2 * n);
  MatrixXd C = H.rightCols(m);
  Eigen::VectorXd tau(m);
  MatrixXd HJ(N, 4 * n);
  HJ.leftCols(2 * n) = H.leftCols(2 * n);
  HJ.rightCols(2 * n) = J.leftCols(2 * n);
  double q1 = 0, q2 = 0;
  LAPACKE_dgeqrf_work(LAPACK_COL_MAJOR, Ni, mi, C.data(), Ni, tau.data(), &q1, -1);
  LAPACKE_dormqr_work(LAPACK_COL_MAJOR, 'L', 'T', Ni, 2 * n2, mi, C.data(), Ni, tau.data(), HJ.data(), Ni, &q2, -1);
  std::vector<double> work(std::max<lapack_int>({static_cast<lapack_int>(q1), static_cast<lapack_int>(q2), 4 * n2}));
  s.info = LAPACKE_dgeqrf_work(LAPACK_COL_MAJOR, Ni, mi, C.data(), Ni, tau.data(), work.data(),
                               static_cast<lapack_int>(work.size()));
  if (s.info == 0)
    s.info = LAPACKE_dormqr_work(LAPACK_COL_MAJOR, 'L', 'T', Ni, 2 * n2, mi, C.data(), Ni, tau.data(), HJ.data(), Ni,
                                 work.data(), static_cast<lapack_int>(work.size()));
  if (s.info != 0) {
    s.info = -1000;
    return s;
  }
  // DARE: QZ runs on the reversed pencil (J2, H2), whose eigenvalues are mu = 1 / lambda with the same right
  // deflating subspaces. QZ deflates small eigenvalues at the bottom first, so for (H2, J2) the wanted |lambda| < 1
  // end up last and dtgsen must move every one of them (measured: 40% of the solve at n = 16); reversed, they are
  // the |mu| > 1 that already sit on top (SLICOT SB02OD does the same).
  MatrixXd H2 = HJ.block(m, 0, 2 * n, 2 * n), J2 = HJ.block(m, 2 * n, 2 * n, 2 * n);
  if (!care) H2.swap(J2);

  s.Z.resize(n2, n2);
  s.ar.resize(n2);
  s.ai.resize(n2);
  s.beta.resize(n2);
  std::vector<lapack_logical> bwork(n2);
  LAPACK_D_SELECT3 sel = care ? select_lhp_pencil : select_outside_unit_circle;
  auto gges = n2 >= kQz3MinOrder ? LAPACKE_dgges3_work : LAPACKE_dgges_work;
  double dummy = 0, query = 0;
  gges(LAPACK_COL_MAJOR, 'N', 'V', 'S', sel, n2, H2.data(), n2, J2.data(), n2, &s.sdim, s.ar.data(), s.ai.data(),
       s.beta.data(), &dummy, 1, s.Z.data(), n2, &query, -1, bwork.data());
  std::vector<double> qzwork(std::max<lapack_int>(8 * n2 + 16, static_cast<lapack_int>(query)));
  s.info = gges(LAPACK_COL_MAJOR, 'N', 'V', 'S', sel, n2, H2.data(), n2, J2.data(), n2, &s.sdim, s.ar.data(),
                s.ai.data(), s.beta.data(), &dummy, 1, s.Z.data(), n2, qzwork.data(),
                static_cast<lapack_int>(qzwork.size()), bwork.data());
  if (!care) {
    // Back to lambda = 1 / mu = beta (ar - i ai) / |alpha|^2 in the (ar + i ai) / beta convention.
    for (Index i = 0; i < n2; ++i) {
      const double ar = s.ar(i), ai = s.ai(i), b = s.beta(i);
      s.ar(i) = b * ar;
      s.ai(i) = -b * ai;
      s.beta(i) = ar * ar + ai * ai;
    }
  }
  return s;
}

// Continuous time: the distance of an eigenvalue to the imaginary axis is measured relative to its own modulus,
// or to this fraction of the spectral scale when it is smaller. A slow mode far below the fastest one is then
// judged by itself ({A = [0 1; 0 1e5], B = [0; 1]}: closed-loop modes -1e-5 and -1e5, spread 1e10, each well off
// the axis), while the floor boundary_tol * kAxisFloorFraction * scale (1e-12 of the scale at the default
// boundary_tol, about 4500 eps) stays above the rounding of a backward-stable QZ or Schur form (eps * scale times
// the eigenvalue's condition) that scatters modes at 0 around it. Modes at |lambda| ~ scale are judged as before:
// CAREX 14 with eps 1e-6 (5e-13 from the axis at |lambda| = 1) stays refused.
constexpr double kAxisFloorFraction = 1e-2;

double axis_distance(double re, double im, double scale) {
  return std::abs(re) / std::max(std::hypot(re, im), kAxisFloorFraction * scale);
}

// Distance of the spectrum to the stability boundary: min axis_distance (CARE; scale max(1, max |lambda|)) or
// min ||lambda| - 1| (DARE), over finite eigenvalues.
double boundary_distance(const Subspace& s, RiccatiKind kind) {
  double scale = 1.0, dist = std::numeric_limits<double>::infinity();
  for (Index i = 0; i < s.ar.size(); ++i)
    if (s.beta(i) != 0) scale = std::max(scale, std::hypot(s.ar(i), s.ai(i)) / std::abs(s.beta(i)));
  for (Index i = 0; i < s.ar.size(); ++i) {
    if (s.beta(i) == 0) continue;
    const double re = s.ar(i) / s.beta(i), im = s.ai(i) / s.beta(i);
    dist = std::min(dist, kind == RiccatiKind::kContinuous ? axis_distance(re, im, scale)
                                                           : std::abs(std::hypot(re, im) - 1));
  }
  return dist;
}

// The same distance for the closed-loop eigenvalues (stable ones: Re < 0, |lambda| < 1).
double closed_loop_distance(const Eigen::VectorXcd& lambda, RiccatiKind kind) {
  const double scale = std::max(1.0, lambda.cwiseAbs().maxCoeff());
  double dist = std::numeric_limits<double>::infinity();
  for (Index i = 0; i < lambda.size(); ++i)
    dist = std::min(dist, kind == RiccatiKind::kContinuous ? axis_distance(lambda(i).real(), lambda(i).imag(), scale)
                                                           : 1.0 - std::abs(lambda(i)));
  return dist;
}

// One Newton (Kleinman / Hewer) correction: X + D with Ac' D + D Ac = -Res (CARE) or Ac' D Ac - D = -Res (DARE).
MatrixXd newton_step(const Problem& p, const MatrixXd& X, const Evaluation& e) {
  const MatrixXd res = 0.5 * (e.res + e.res.transpose());
  const MatrixXd Act = e.Ac.transpose();
  const MatrixXd D = p.kind == RiccatiKind::kContinuous ? solve_continuous_lyapunov(Act, res)
                                                        : solve_discrete_lyapunov(Act, res);
  return X + D;
}

// Newton correction from the Schur form of a Schur method, without a new Schur form of the closed loop. With V =
// diag(d) U1 the unscaled basis of the selected subspace, the closed loop of X0 = U2 U1^{-1} is similar to the
// selected block T11: A - BK = V T11 V^{-1} (CARE, Hamiltonian matrix) and (A - BK)^{-1} = V T11 V^{-1} (DARE,
// inverse symplectic matrix), up to the rounding of the Schur form. In E = V' D V the correction equation becomes
// triangular: T11' E + E T11 = -V' Res V (CARE), T11' E T11 - E = T11' (V' Res V) T11 (DARE, solved on the
// flipped transpose P T11' P, which is upper quasi-triangular). The operator stays that of X0 at every step (a
// simplified Newton iteration): it differs from the current closed loop's by O(eps / rcond(U1) + ||X - X0||),
// which makes its convergence linear at that rate. So it serves the first step (exact Newton instead when that
// step does not gain kNewtonMinGain) and steps within kSchurStepFloorFactor of the floor; other steps are exact.
// Saves the n x n Schur form of each exact step (callgrind: 11-20% of the instructions of a solve, n = 8-32).
class SchurCorrection {
 public:
  SchurCorrection(const Problem& p, const Subspace& s, const MatrixXd& U1_lu, const std::vector<lapack_int>& ipiv)
      : care_(p.kind == RiccatiKind::kContinuous), lu_(U1_lu), ipiv_(ipiv), d_(s.scale.head(p.n)) {
    const Index n = p.n;
    T11_ = s.T.topLeftCorner(n, n);
    if (!care_) Tflip_ = T11_.transpose().reverse();
    V_ = d_.asDiagonal() * s.Z.topLeftCorner(n, n);
  }

  // X + D for the residual of the evaluation e; throws NumericalError when the triangular equation is singular.
  MatrixXd step(const MatrixXd& X, const Evaluation& e) const {
    const Index n = X.rows();
    const lapack_int ni = static_cast<lapack_int>(n);
    const MatrixXd res = 0.5 * (e.res + e.res.transpose());
    const MatrixXd F = V_.transpose() * res * V_;
    MatrixXd E;
    if (care_) {
      E = solve_transposed_lyapunov_schur(T11_, -F);
    } else {
      const MatrixXd G = T11_.transpose() * F * T11_;
      E = solve_stein_schur(Tflip_, G.reverse()).reverse();
    }
    // D = V^{-T} E V^{-1} = diag(1/d) U1^{-T} E U1^{-1} diag(1/d), by two transposed solves with the LU of U1.
    LAPACKE_dgetrs_work(LAPACK_COL_MAJOR, 'T', ni, ni, lu_.data(), ni, ipiv_.data(), E.data(), ni);
    MatrixXd Wt = E.transpose();
    LAPACKE_dgetrs_work(LAPACK_COL_MAJOR, 'T', ni, ni, lu_.data(), ni, ipiv_.data(), Wt.data(), ni);
    MatrixXd Xn = X;
    for (Index j = 0; j < n; ++j)
      for (Index i = 0; i < n; ++i) Xn(i, j) += Wt(j, i) / (d_(i) * d_(j));
    return Xn;
  }

 private:
  bool care_;
  const MatrixXd& lu_;
  const std::vector<lapack_int>& ipiv_;
  Eigen::VectorXd d_;
  MatrixXd T11_, Tflip_, V_;
};

RiccatiResult fail(RiccatiStatus status, const std::string& message) {
  RiccatiResult r;
  r.status = status;
  r.message = message;
  return r;
}

// A structural reason found by the diagnosis means no stabilizing solution; without one, `fallback_status`.
RiccatiResult no_solution(const Problem& p, const std::string& fallback,
                          RiccatiStatus fallback_status = RiccatiStatus::kNoStabilizingSolution) {
  const std::string why = diagnose(p);
  return why.empty() ? fail(fallback_status, fallback) : fail(RiccatiStatus::kNoStabilizingSolution, why);
}

// X from the stable subspace s, its refinement, and the checks on the result.
RiccatiResult finish(const Problem& p, const Subspace& s, const RiccatiOptions& o) {
  const Index n = p.n;
  const bool care = p.kind == RiccatiKind::kContinuous;
  const char* pencil = care ? "Hamiltonian" : "symplectic";
  const char* boundary = care ? "the imaginary axis" : "the unit circle";

  // dgees: N+1 reordering failed, N+2 rounding moved a selected eigenvalue; dgges: N+2 the same, N+3 dtgsen failed.
  const lapack_int N = static_cast<lapack_int>(2 * n);
  const bool reorder_failed = s.schur ? (s.info == N + 1 || s.info == N + 2) : (s.info == N + 2 || s.info == N + 3);
  if (reorder_failed)
    return no_solution(p, std::string("the ") + pencil + " pencil has eigenvalues too close to " + boundary +
                              " to separate the stable subspace (LAPACK reordering info " + std::to_string(s.info) +
                              ")");
  if (s.info != 0)
    return fail(RiccatiStatus::kNumericalFailure, std::string(s.method) + " failed (LAPACK info " +
                                                      std::to_string(s.info) + ")");
  if (s.sdim != n)
    return no_solution(p, std::string("the ") + pencil + " pencil has " + std::to_string(s.sdim) +
                              " stable eigenvalues, expected " + std::to_string(n) + ": eigenvalues on " + boundary);
  const double dist = boundary_distance(s, p.kind);
  if (dist <= o.boundary_tol)
    return no_solution(p, std::string("the ") + pencil + " pencil has eigenvalues on or too close to " + boundary +
                              " (relative distance " + fmt("%.3g", dist) + " <= options.boundary_tol " +
                              fmt("%.3g", o.boundary_tol) + ")");

  // X = U2 U1^{-1} from the scaled basis, then undo the symplectic scaling.
  const lapack_int ni = static_cast<lapack_int>(n);
  MatrixXd U1 = s.Z.topLeftCorner(n, n);
  MatrixXd Yt = s.Z.block(n, 0, n, n).transpose();
  const double anorm = U1.cwiseAbs().colwise().sum().maxCoeff();
  std::vector<lapack_int> ipiv(n);
  lapack_int info = LAPACKE_dgetrf_work(LAPACK_COL_MAJOR, ni, ni, U1.data(), ni, ipiv.data());
  double rcond = 0;
  if (info == 0) {
    std::vector<double> work(4 * n);
    std::vector<lapack_int> iwork(n);
    LAPACKE_dgecon_work(LAPACK_COL_MAJOR, '1', ni, U1.data(), ni, anorm, &rcond, work.data(), iwork.data());
  }
  if (info != 0 || !(rcond >= kEps)) {
    RiccatiResult r = no_solution(p,
                                  "the stable deflating subspace is numerically not the graph of a matrix (basis U1 "
                                  "singular to working precision, rcond " + fmt("%.3g", rcond) + ")",
                                  RiccatiStatus::kNumericalFailure);
    r.rcond = rcond;
    return r;
  }
  LAPACKE_dgetrs_work(LAPACK_COL_MAJOR, 'T', ni, ni, U1.data(), ni, ipiv.data(), Yt.data(), ni);
  MatrixXd X(n, n);
  for (Index j = 0; j < n; ++j)
    for (Index i = 0; i < n; ++i) X(i, j) = Yt(j, i) / (s.scale(i) * s.scale(j));
  X = 0.5 * (X + X.transpose()).eval();

  Evaluation e = evaluate(p, X);
  std::optional<SchurCorrection> schur_correction;
  if (s.schur) schur_correction.emplace(p, s, U1, ipiv);
  // A candidate step from X: the Schur-form correction or an exact one; empty when it fails or does not lower
  // the residual.
  struct Candidate {
    MatrixXd X;
    Evaluation e;
  };
  auto attempt = [&](bool from_schur_form) -> std::optional<Candidate> {
    MatrixXd Xn;
    try {
      Xn = from_schur_form ? schur_correction->step(X, e) : newton_step(p, X, e);
    } catch (const NumericalError&) {
      return std::nullopt;  // the correction equation is singular for the current closed loop
    }
    Xn = 0.5 * (Xn + Xn.transpose()).eval();
    Evaluation en = evaluate(p, Xn);
    if (!(en.norms.rel < e.norms.rel)) return std::nullopt;
    return Candidate{std::move(Xn), std::move(en)};
  };
  int steps = 0;
  for (int k = 0; k < o.max_newton_steps && !(e.norms.rel <= kNewtonTarget); ++k) {
    check_interrupted("the Riccati refinement");
    std::optional<Candidate> c;
    if (schur_correction) {
      c = attempt(true);
      // A Schur-form step is tried first, and again only from within kSchurStepFloorFactor of the floor (below),
      // where what is left is rounding: a step that then fails to lower the residual ends the refinement, as an
      // exact one would (measured on the benchmark cases: the exact step is then rejected too). A first step
      // that does not gain kNewtonMinGain means the operator of X0 does not fit: exact Newton from here on.
      if (steps > 0 && !c) break;
      if (steps == 0 &&
          (!c || !(c->e.norms.rel * kNewtonMinGain <= e.norms.rel || c->e.norms.rel <= newton_floor(n)))) {
        schur_correction.reset();
        c.reset();
      }
    }
    if (!c) c = attempt(false);
    if (!c) break;
    const bool converging = c->e.norms.rel * kNewtonMinGain <= e.norms.rel;
    X = std::move(c->X);
    e = std::move(c->e);
    ++steps;
    if (!converging || e.norms.rel <= newton_floor(n)) break;
    // Still far above the floor after a Schur-form step: its linear rate (the operator error) would show in the
    // next steps; exact, quadratic Newton from here on (CAREX 17, rcond(U1) 1e-10: Schur-form steps gain 3e3
    // each and stop at 1e-15, exact steps reach 1e-16).
    if (schur_correction && e.norms.rel > kSchurStepFloorFactor * newton_floor(n)) schur_correction.reset();
  }

  RiccatiResult r;
  r.rcond = rcond;
  r.newton_steps = steps;
  r.X = std::move(X);
  r.K = std::move(e.K);
  r.residual_abs = e.norms.abs;
  r.residual_rel = e.norms.rel;
  if (!r.K.allFinite()) {
    r.status = RiccatiStatus::kNoStabilizingSolution;
    r.message = "R + B'XB is singular at the computed X: the gain is undefined";
    return r;
  }
  r.closed_loop_eigenvalues = eigenvalues(e.Ac);
  const StabilityMargin margin = stability_margin_of(r.closed_loop_eigenvalues, domain_of(p.kind));
  if (!margin.stable) {
    const std::string why = diagnose(p);
    r.status = why.empty() ? RiccatiStatus::kNumericalFailure : RiccatiStatus::kNoStabilizingSolution;
    r.message = why.empty() ? std::string("the computed X is not stabilizing (closed-loop ") +
                                  (care ? "spectral abscissa " : "spectral radius ") + fmt("%.6g", margin.value) +
                                  "): the problem is too ill-conditioned near " + boundary
                            : why;
    return r;
  }
  // The same boundary tolerance and distance as for the pencil, on the closed loop.
  const double cl_dist = closed_loop_distance(r.closed_loop_eigenvalues, p.kind);
  if (cl_dist <= o.boundary_tol) {
    r.status = RiccatiStatus::kNoStabilizingSolution;
    r.message = std::string("the closed loop has eigenvalues too close to ") + boundary + " (" +
                (care ? "relative distance " : "margin ") + fmt("%.3g", cl_dist) + " <= options.boundary_tol " +
                fmt("%.3g", o.boundary_tol) + ")";
    return r;
  }
  if (!(r.residual_rel <= o.accept_residual_rel)) {
    r.status = RiccatiStatus::kNumericalFailure;
    r.message = "relative residual " + fmt("%.3g", r.residual_rel) + " exceeds options.accept_residual_rel " +
                fmt("%.3g", o.accept_residual_rel);
    return r;
  }
  r.status = RiccatiStatus::kSolved;
  r.message = std::string("solved by ") + s.method + ", " + std::to_string(steps) + " Newton step" +
              (steps == 1 ? "" : "s") + " kept";
  return r;
}

RiccatiResult solve(const Problem& p, const RiccatiOptions& o) {
  if (p.kind == RiccatiKind::kContinuous) {
    Eigen::LLT<MatrixXd> llt(p.R);
    return finish(p, llt.rcond() >= kSchurMinRcondR ? care_schur(p, llt, o.balance) : extended_pencil_qz(p, o.balance),
                  o);
  }
  // DARE: the Schur method on the symplectic matrix needs R and A~ = A - B R^{-1} S' invertible; with both well
  // conditioned it is tried first, and its result stands when it is solved at the refinement floor. Anything
  // else (a failure, whose diagnosis belongs to the pencil, or a residual above the floor) is settled by the
  // extended pencil, which never inverts A or R; of two solved results the one with the lower residual is kept.
  Eigen::LLT<MatrixXd> llt(p.R);
  if (llt.info() == Eigen::Success && llt.rcond() >= kSchurMinRcondR) {
    MatrixXd At = p.A, Qt = p.Q;
    if (p.has_S) {
      const MatrixXd RinvSt = llt.solve(p.S.transpose());
      At.noalias() -= p.B * RinvSt;
      Qt.noalias() -= p.S * RinvSt;
    }
    const Eigen::PartialPivLU<MatrixXd> lu(At);
    if (lu.rcond() >= kSymplecticMinRcondA) {
      RiccatiResult fast = finish(p, dare_schur(p, llt, At, Qt, lu, o.balance), o);
      if (fast.status == RiccatiStatus::kSolved && fast.residual_rel <= newton_floor(p.n)) return fast;
      RiccatiResult robust = finish(p, extended_pencil_qz(p, o.balance), o);
      const bool keep_fast = fast.status == RiccatiStatus::kSolved &&
                             !(robust.status == RiccatiStatus::kSolved && robust.residual_rel < fast.residual_rel);
      return keep_fast ? fast : robust;
    }
  }
  return finish(p, extended_pencil_qz(p, o.balance), o);
}

}  // namespace

const char* to_string(RiccatiStatus s) {
  switch (s) {
    case RiccatiStatus::kSolved:
      return "solved";
    case RiccatiStatus::kNoStabilizingSolution:
      return "no_stabilizing_solution";
    case RiccatiStatus::kNumericalFailure:
      return "numerical_failure";
  }
  return "numerical_failure";
}

RiccatiResult solve_care(const Ref& A, const Ref& B, const Ref& Q, const Ref& R, const Ref& S,
                         const RiccatiOptions& options) {
  validate(RiccatiKind::kContinuous, A, B, Q, R, S, options);
  return solve(make_problem(RiccatiKind::kContinuous, A, B, Q, R, S), options);
}

RiccatiResult solve_dare(const Ref& A, const Ref& B, const Ref& Q, const Ref& R, const Ref& S,
                         const RiccatiOptions& options) {
  validate(RiccatiKind::kDiscrete, A, B, Q, R, S, options);
  return solve(make_problem(RiccatiKind::kDiscrete, A, B, Q, R, S), options);
}

RiccatiResidual riccati_residual(RiccatiKind kind, const Ref& A, const Ref& B, const Ref& Q, const Ref& R,
                                 const Ref& S, const Ref& X) {
  validate(kind, A, B, Q, R, S, RiccatiOptions{});
  require(X.rows() == A.rows() && X.cols() == A.rows(),
          "X: expected " + dims(A.rows(), A.rows()) + " (the size of A), found " + dims(X.rows(), X.cols()));
  require_finite(X, "X");
  return evaluate(make_problem(kind, A, B, Q, R, S), X).norms;
}

}  // namespace mcv::verify
