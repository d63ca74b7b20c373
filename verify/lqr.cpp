#include "verify/lqr.h"

#include <unsupported/Eigen/MatrixFunctions>

#include <cmath>
#include <string>

#include "core/error.h"

namespace mcv::verify {

namespace {

LqrResult from_riccati(RiccatiResult r, const char* who) {
  if (r.status != RiccatiStatus::kSolved)
    throw NumericalError(std::string(who) + ": " + to_string(r.status) + ": " + r.message);
  LqrResult out;
  out.K = r.K;
  out.S = r.X;
  out.closed_loop_eigenvalues = r.closed_loop_eigenvalues;
  out.riccati = std::move(r);
  return out;
}

}  // namespace

LqrResult lqr_continuous(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B,
                         const Eigen::Ref<const Eigen::MatrixXd>& Q, const Eigen::Ref<const Eigen::MatrixXd>& R,
                         const Eigen::Ref<const Eigen::MatrixXd>& N, const RiccatiOptions& options) {
  return from_riccati(solve_care(A, B, Q, R, N, options), "lqr_continuous");
}

LqrResult lqr_discrete(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B,
                       const Eigen::Ref<const Eigen::MatrixXd>& Q, const Eigen::Ref<const Eigen::MatrixXd>& R,
                       const Eigen::Ref<const Eigen::MatrixXd>& N, const RiccatiOptions& options) {
  return from_riccati(solve_dare(A, B, Q, R, N, options), "lqr_discrete");
}

ZohDiscretization discretize_zoh(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                 const Eigen::Ref<const Eigen::MatrixXd>& B, double dt) {
  const Eigen::Index n = A.rows(), m = B.cols();
  require(n >= 1 && A.cols() == n,
          "A: expected a non-empty square matrix, found " + std::to_string(A.rows()) + " x " + std::to_string(A.cols()));
  require(B.rows() == n && m >= 1, "B: expected " + std::to_string(n) +
                                       " rows (the rows of A) and at least one column, found " +
                                       std::to_string(B.rows()) + " x " + std::to_string(B.cols()));
  require(A.allFinite(), "A: entries must be finite (found NaN or Inf)");
  require(B.allFinite(), "B: entries must be finite (found NaN or Inf)");
  require(std::isfinite(dt) && dt > 0, "dt: expected a finite period > 0");
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + m, n + m);
  M.topLeftCorner(n, n) = A * dt;
  M.topRightCorner(n, m) = B * dt;
  const Eigen::MatrixXd E = M.exp();
  return {E.topLeftCorner(n, n), E.topRightCorner(n, m)};
}

}  // namespace mcv::verify
