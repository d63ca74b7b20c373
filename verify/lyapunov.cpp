#include "verify/lyapunov.h"

#include <lapacke.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/error.h"

namespace mcv::verify {

namespace {

void require_square(const Eigen::Ref<const Eigen::MatrixXd>& M, const char* name) {
  require(M.rows() >= 1 && M.rows() == M.cols(), std::string(name) + ": expected a non-empty square matrix, found " +
                                                     std::to_string(M.rows()) + " x " + std::to_string(M.cols()));
  require(M.allFinite(), std::string(name) + ": entries must be finite (found NaN or Inf)");
}

void require_shape(const Eigen::Ref<const Eigen::MatrixXd>& M, Eigen::Index rows, Eigen::Index cols,
                   const char* name, const char* why) {
  require(M.rows() == rows && M.cols() == cols, std::string(name) + ": expected " + std::to_string(rows) + " x " +
                                                    std::to_string(cols) + " (" + why + "), found " +
                                                    std::to_string(M.rows()) + " x " + std::to_string(M.cols()));
  require(M.allFinite(), std::string(name) + ": entries must be finite (found NaN or Inf)");
}

// Real Schur form A = U T U' (T upper quasi-triangular with standardized 2 x 2 blocks).
void real_schur(const Eigen::Ref<const Eigen::MatrixXd>& A, Eigen::MatrixXd* T, Eigen::MatrixXd* U,
                const char* who) {
  const lapack_int n = static_cast<lapack_int>(A.rows());
  *T = A;
  U->resize(n, n);
  std::vector<double> wr(n), wi(n);
  lapack_int sdim = 0;
  double query = 0;
  LAPACKE_dgees_work(LAPACK_COL_MAJOR, 'V', 'N', nullptr, n, T->data(), n, &sdim, wr.data(), wi.data(), U->data(),
                     n, &query, -1, nullptr);
  std::vector<double> work(std::max<lapack_int>(3 * n, static_cast<lapack_int>(query)));
  const lapack_int info =
      LAPACKE_dgees_work(LAPACK_COL_MAJOR, 'V', 'N', nullptr, n, T->data(), n, &sdim, wr.data(), wi.data(),
                         U->data(), n, work.data(), static_cast<lapack_int>(work.size()), nullptr);
  if (info != 0)
    throw NumericalError(std::string(who) + ": real Schur decomposition failed (LAPACK dgees info " +
                         std::to_string(info) + ")");
}

// Solves op(T1) Y + Y op(T2) = C in place (dtrsyl, isgn = +1) and undoes its overflow scaling.
void triangular_sylvester(char tran2, const Eigen::MatrixXd& T1, const Eigen::MatrixXd& T2, Eigen::MatrixXd* C,
                          const char* who) {
  double scale = 1.0;
  const lapack_int m = static_cast<lapack_int>(C->rows()), n = static_cast<lapack_int>(C->cols());
  const lapack_int info = LAPACKE_dtrsyl_work(LAPACK_COL_MAJOR, 'N', tran2, 1, m, n, T1.data(), m, T2.data(), n,
                                              C->data(), m, &scale);
  if (info < 0) throw NumericalError(std::string(who) + ": LAPACK dtrsyl rejected argument " + std::to_string(-info));
  if (info == 1)
    throw NumericalError(std::string(who) +
                         ": the equation is singular or nearly so (the coefficient matrices have eigenvalues "
                         "lambda_i + mu_j close to 0; LAPACK dtrsyl had to perturb them)");
  if (scale != 1.0) *C /= scale;
}

bool exactly_symmetric(const Eigen::Ref<const Eigen::MatrixXd>& M) { return M == M.transpose(); }

// Diagonal block starts of an upper quasi-triangular matrix (2 x 2 blocks where the subdiagonal is non-zero).
std::vector<Eigen::Index> block_starts(const Eigen::MatrixXd& T) {
  std::vector<Eigen::Index> starts;
  const Eigen::Index n = T.rows();
  for (Eigen::Index k = 0; k < n;) {
    starts.push_back(k);
    k += (k + 1 < n && T(k + 1, k) != 0.0) ? 2 : 1;
  }
  starts.push_back(n);
  return starts;
}

// One diagonal block of the Stein back substitution, sizes fixed at compile time (ZI, ZJ in {1, 2}): the
// (ZI ZJ) x (ZI ZJ) Kronecker system (T_jj kron T_ii - I) vec(Y_ij) = vec(r), r = rhs_ij - T_i,below Z_below. With
// dynamic sizes the small-matrix setup cost most of the back substitution (callgrind, n = 64: a third in the
// 4 x 4 LU, two fifths in the dispatch of the short products; fixed sizes: 3-4% fewer instructions in a DARE solve).
template <int ZI, int ZJ>
void stein_block(const Eigen::MatrixXd& T, const Eigen::MatrixXd& rhs, Eigen::Index i0, Eigen::Index j0,
                 double singular_tol, Eigen::MatrixXd* Y, Eigen::MatrixXd* Z) {
  constexpr int N = ZI * ZJ;
  const Eigen::Index n = T.rows(), below = n - (i0 + ZI);
  Eigen::Matrix<double, ZI, ZJ> r = rhs.block<ZI, ZJ>(i0, 0);
  if (below > 0)
    r.noalias() -= T.block(i0, i0 + ZI, ZI, below).lazyProduct(Z->block(i0 + ZI, 0, below, ZJ));
  const Eigen::Matrix<double, ZI, ZI> Tii = T.block<ZI, ZI>(i0, i0);
  const Eigen::Matrix<double, ZJ, ZJ> Tjj = T.block<ZJ, ZJ>(j0, j0);
  Eigen::Matrix<double, N, N> K;
  for (int a = 0; a < ZJ; ++a)
    for (int b = 0; b < ZJ; ++b) K.template block<ZI, ZI>(a * ZI, b * ZI) = Tjj(a, b) * Tii;
  K.diagonal().array() -= 1.0;
  const Eigen::FullPivLU<Eigen::Matrix<double, N, N>> lu(K);
  const double min_pivot = lu.matrixLU().diagonal().cwiseAbs().minCoeff();
  if (!(min_pivot > singular_tol))
    throw NumericalError(
        "solve_discrete_lyapunov: the equation is singular to working precision (A has eigenvalues with "
        "lambda_i * lambda_j close to 1)");
  const Eigen::Matrix<double, N, 1> v = lu.solve(Eigen::Map<const Eigen::Matrix<double, N, 1>>(r.data()));
  const Eigen::Map<const Eigen::Matrix<double, ZI, ZJ>> Yij(v.data());
  Y->block<ZI, ZJ>(i0, j0) = Yij;
  Z->block<ZI, ZJ>(i0, 0).noalias() = Yij * Tjj.transpose();
}

// Solves T Y T' - Y = F for Y (n x n), T upper quasi-triangular: column blocks from the right, and within each
// column block row blocks from the bottom, each a (<= 4) x (<= 4) Kronecker system
// (T_jj kron T_ii - I) vec(Y_ij) = vec(F_ij - known terms).
Eigen::MatrixXd triangular_stein(const Eigen::MatrixXd& T, const Eigen::MatrixXd& F) {
  const Eigen::Index n = T.rows();
  const std::vector<Eigen::Index> st = block_starts(T);
  const int nb = static_cast<int>(st.size()) - 1;
  const double tmax = std::max(1.0, T.cwiseAbs().maxCoeff());
  const double singular_tol = 8 * std::numeric_limits<double>::epsilon() * tmax * tmax;
  Eigen::MatrixXd Y(n, n), W(n, n);  // W(:, l) = T Y(:, l) for the column blocks already solved
  Eigen::MatrixXd rhs(n, 2), Z(n, 2);
  for (int jb = nb - 1; jb >= 0; --jb) {
    const Eigen::Index j0 = st[jb], zj = st[jb + 1] - j0, tail = n - (j0 + zj);
    rhs.leftCols(zj) = F.middleCols(j0, zj);
    if (tail > 0) rhs.leftCols(zj).noalias() -= W.rightCols(tail) * T.block(j0, j0 + zj, zj, tail).transpose();
    for (int ib = nb - 1; ib >= 0; --ib) {
      const Eigen::Index i0 = st[ib], zi = st[ib + 1] - i0;
      if (zi == 1 && zj == 1)
        stein_block<1, 1>(T, rhs, i0, j0, singular_tol, &Y, &Z);
      else if (zi == 1)
        stein_block<1, 2>(T, rhs, i0, j0, singular_tol, &Y, &Z);
      else if (zj == 1)
        stein_block<2, 1>(T, rhs, i0, j0, singular_tol, &Y, &Z);
      else
        stein_block<2, 2>(T, rhs, i0, j0, singular_tol, &Y, &Z);
    }
    // T is upper quasi-triangular: T Y(:, j) uses every row of Y(:, j); a triangular view would skip zeros only.
    W.middleCols(j0, zj).noalias() = T * Y.middleCols(j0, zj);
  }
  return Y;
}

}  // namespace

Eigen::MatrixXd solve_continuous_lyapunov(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                          const Eigen::Ref<const Eigen::MatrixXd>& Q) {
  require_square(A, "A");
  require_shape(Q, A.rows(), A.rows(), "Q", "the size of A");
  Eigen::MatrixXd T, U;
  real_schur(A, &T, &U, "solve_continuous_lyapunov");
  // A = U T U': T Y + Y T' = -U' Q U with Y = U' X U.
  Eigen::MatrixXd C = -(U.transpose() * Q * U);
  triangular_sylvester('T', T, T, &C, "solve_continuous_lyapunov");
  Eigen::MatrixXd X = U * C * U.transpose();
  if (exactly_symmetric(Q)) X = 0.5 * (X + X.transpose()).eval();
  return X;
}

Eigen::MatrixXd solve_discrete_lyapunov(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                        const Eigen::Ref<const Eigen::MatrixXd>& Q) {
  require_square(A, "A");
  require_shape(Q, A.rows(), A.rows(), "Q", "the size of A");
  Eigen::MatrixXd T, U;
  real_schur(A, &T, &U, "solve_discrete_lyapunov");
  // A = U T U': T Y T' - Y = -U' Q U with Y = U' X U.
  const Eigen::MatrixXd F = -(U.transpose() * Q * U);
  const Eigen::MatrixXd Y = triangular_stein(T, F);
  Eigen::MatrixXd X = U * Y * U.transpose();
  if (exactly_symmetric(Q)) X = 0.5 * (X + X.transpose()).eval();
  return X;
}

Eigen::MatrixXd solve_transposed_lyapunov_schur(const Eigen::MatrixXd& T, const Eigen::MatrixXd& C) {
  assert(T.rows() == T.cols() && C.rows() == T.rows() && C.cols() == T.rows());
  Eigen::MatrixXd Y = C;
  // dtrsyl: op(T1) Y + Y op(T2) = C with op(T1) = T', op(T2) = T.
  double scale = 1.0;
  const lapack_int n = static_cast<lapack_int>(T.rows());
  const lapack_int info =
      LAPACKE_dtrsyl_work(LAPACK_COL_MAJOR, 'T', 'N', 1, n, n, T.data(), n, T.data(), n, Y.data(), n, &scale);
  if (info < 0)
    throw NumericalError("solve_transposed_lyapunov_schur: LAPACK dtrsyl rejected argument " + std::to_string(-info));
  if (info == 1)
    throw NumericalError(
        "solve_transposed_lyapunov_schur: the equation is singular or nearly so (T has eigenvalues lambda_i + "
        "lambda_j close to 0; LAPACK dtrsyl had to perturb them)");
  if (scale != 1.0) Y /= scale;
  return Y;
}

Eigen::MatrixXd solve_stein_schur(const Eigen::MatrixXd& T, const Eigen::MatrixXd& F) {
  assert(T.rows() == T.cols() && F.rows() == T.rows() && F.cols() == T.rows());
  return triangular_stein(T, F);
}

Eigen::MatrixXd solve_sylvester(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B,
                                const Eigen::Ref<const Eigen::MatrixXd>& C) {
  require_square(A, "A");
  require_square(B, "B");
  require_shape(C, A.rows(), B.rows(), "C", "rows of A by columns of B");
  Eigen::MatrixXd TA, UA, TB, UB;
  real_schur(A, &TA, &UA, "solve_sylvester");
  real_schur(B, &TB, &UB, "solve_sylvester");
  // T_A Y + Y T_B = U_A' C U_B with Y = U_A' X U_B.
  Eigen::MatrixXd Y = UA.transpose() * C * UB;
  triangular_sylvester('N', TA, TB, &Y, "solve_sylvester");
  return UA * Y * UB.transpose();
}

}  // namespace mcv::verify
