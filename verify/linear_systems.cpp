#include "verify/linear_systems.h"

#include <lapacke.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <vector>

#include "core/error.h"

namespace mcv::verify {

namespace {

void require_square_finite(const Eigen::Ref<const Eigen::MatrixXd>& A, const char* name) {
  require(A.rows() >= 1 && A.rows() == A.cols(),
          std::string(name) + ": expected a non-empty square matrix, found " + std::to_string(A.rows()) + " x " +
              std::to_string(A.cols()));
  require(A.allFinite(), std::string(name) + ": entries must be finite (found NaN or Inf)");
}

// SLICOT (Fortran 77, libslicot): INTEGER is 32-bit in Debian's build; gfortran appends the lengths of
// CHARACTER arguments as trailing size_t parameters.
extern "C" {
void tb01id_(const char* job, const int* n, const int* m, const int* p, double* maxred, double* a, const int* lda,
             double* b, const int* ldb, double* c, const int* ldc, double* scale, int* info, std::size_t job_len);
void ab01nd_(const char* jobz, const int* n, const int* m, double* a, const int* lda, double* b, const int* ldb,
             int* ncont, int* indcon, int* nblk, double* z, const int* ldz, double* tau, const double* tol,
             int* iwork, double* dwork, const int* ldwork, int* info, std::size_t jobz_len);
}

// Largest reduction of the 1-norm of [A B] that one balancing sweep may make at a zero row or column (TB01ID's
// MAXRED): large enough to undo state scalings of 1e8 (the spread the tests cover) in a few sweeps.
constexpr double kBalanceMaxReduction = 1e10;

// The staircase form of (A, B): the order of the controllable part and the block Ah of the rest.
struct Staircase {
  Eigen::Index order = 0;
  Eigen::MatrixXd hidden;      // Ah, (n - order) x (n - order)
  double balanced_norm = 0.0;  // ||A||_F after balancing
};

// Inputs scaled to unit norm (zero columns dropped: they contribute nothing), then TB01ID and AB01ND.
Staircase staircase(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B,
                    double tol) {
  const int n = static_cast<int>(A.rows());
  Eigen::MatrixXd a = A;
  std::vector<Eigen::Index> used;
  for (Eigen::Index j = 0; j < B.cols(); ++j)
    if (B.col(j).norm() > 0) used.push_back(j);
  Staircase out;
  if (used.empty()) {  // no input reaches any state
    out.hidden = a;
    out.balanced_norm = a.norm();
    return out;
  }
  const int m = static_cast<int>(used.size());
  Eigen::MatrixXd b(n, m);
  for (int k = 0; k < m; ++k) b.col(k) = B.col(used[static_cast<std::size_t>(k)]).normalized();
  double maxred = kBalanceMaxReduction, c = 0;
  const int zero = 0, one = 1;
  std::vector<double> scale(static_cast<std::size_t>(n));
  int info = 0;
  tb01id_("B", &n, &m, &zero, &maxred, a.data(), &n, b.data(), &n, &c, &one, scale.data(), &info, 1);
  if (info != 0) throw NumericalError("balancing: SLICOT TB01ID failed (info " + std::to_string(info) + ")");
  out.balanced_norm = a.norm();
  int ncont = 0, indcon = 0;
  std::vector<int> nblk(static_cast<std::size_t>(n)), iwork(static_cast<std::size_t>(m));
  std::vector<double> tau(static_cast<std::size_t>(n));
  const int ldwork = std::max({1, n, 3 * m});
  std::vector<double> dwork(static_cast<std::size_t>(ldwork));
  double z = 0;
  ab01nd_("N", &n, &m, a.data(), &n, b.data(), &n, &ncont, &indcon, nblk.data(), &z, &one, tau.data(), &tol,
          iwork.data(), dwork.data(), &ldwork, &info, 1);
  if (info != 0) throw NumericalError("staircase form: SLICOT AB01ND failed (info " + std::to_string(info) + ")");
  out.order = ncont;
  out.hidden = a.bottomRightCorner(n - ncont, n - ncont);
  return out;
}

// How far lambda lies into the region a test refuses, in units of its slack (>= 0: inside, refused).
using Depth = std::function<double(std::complex<double> lambda, double slack)>;

Depth unstable_depth(TimeDomain domain) {
  if (domain == TimeDomain::kContinuous)
    return [](std::complex<double> l, double slack) { return (l.real() + slack) / slack; };
  return [](std::complex<double> l, double slack) { return (std::abs(l) - 1.0 + slack) / slack; };
}

Depth boundary_depth(TimeDomain domain, double boundary_tol) {
  if (domain == TimeDomain::kContinuous)
    return [=](std::complex<double> l, double slack) {
      return (slack + boundary_tol * std::max(std::abs(l), slack) - std::abs(l.real())) / slack;
    };
  return [=](std::complex<double> l, double slack) {
    return (slack + boundary_tol - std::abs(std::abs(l) - 1.0)) / slack;
  };
}

// The staircase of (A, B) and the verdict on its hidden modes: the deepest one with depth >= 0 is the offender.
StructureResult classify(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B,
                         double tol, const Depth& depth, const std::string& what) {
  const Staircase s = staircase(A, B, tol);
  StructureResult r;
  r.order = s.order;
  if (s.hidden.size() == 0) {
    r.hidden_eigenvalues.resize(0);
    return r;
  }
  r.hidden_eigenvalues = eigenvalues(s.hidden);
  const double hidden_norm = s.hidden.norm();
  double worst = -std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < r.hidden_eigenvalues.size(); ++i) {
    const std::complex<double> l = r.hidden_eigenvalues(i);
    const double d = depth(l, hidden_mode_slack(l, hidden_norm, s.balanced_norm, A.rows()));
    if (d >= 0 && d > worst && l.imag() >= 0) {  // of a conjugate pair, name the one with Im >= 0
      worst = d;
      r.holds = false;
      r.eigenvalue = l;
    }
  }
  if (!r.holds)
    r.message = what + " eigenvalue " + format_complex(r.eigenvalue) + " (staircase form: " +
                std::to_string(r.order) + " of " + std::to_string(A.rows()) + " states " +
                (what.find("unobservable") == std::string::npos ? "controllable" : "observable") + ")";
  return r;
}

void require_tol(double tol, const char* name) {
  require(std::isfinite(tol) && tol >= 0 && tol < 1,
          std::string(name) + ": expected a finite tolerance in [0, 1) (0: SLICOT's default n^2 eps)");
}

}  // namespace

const char* to_string(TimeDomain d) { return d == TimeDomain::kContinuous ? "continuous" : "discrete"; }

std::string format_complex(std::complex<double> z) {
  char buf[96];
  if (z.imag() == 0.0)
    std::snprintf(buf, sizeof buf, "%.6g", z.real());
  else
    std::snprintf(buf, sizeof buf, "%.6g %c %.6gi", z.real(), z.imag() < 0 ? '-' : '+', std::abs(z.imag()));
  return buf;
}

Eigen::VectorXcd eigenvalues(const Eigen::Ref<const Eigen::MatrixXd>& A) {
  require_square_finite(A, "A");
  const lapack_int n = static_cast<lapack_int>(A.rows());
  Eigen::MatrixXd a = A;  // dgeev overwrites its input
  std::vector<double> wr(n), wi(n);
  double dummy = 0, query = 0;
  lapack_int info = LAPACKE_dgeev_work(LAPACK_COL_MAJOR, 'N', 'N', n, a.data(), n, wr.data(), wi.data(), &dummy, 1,
                                       &dummy, 1, &query, -1);
  std::vector<double> work(std::max<lapack_int>(1, static_cast<lapack_int>(query)));
  info = LAPACKE_dgeev_work(LAPACK_COL_MAJOR, 'N', 'N', n, a.data(), n, wr.data(), wi.data(), &dummy, 1, &dummy, 1,
                            work.data(), static_cast<lapack_int>(work.size()));
  if (info != 0) throw NumericalError("eigenvalues: LAPACK dgeev failed (info " + std::to_string(info) + ")");
  Eigen::VectorXcd out(n);
  for (lapack_int i = 0; i < n; ++i) out(i) = {wr[i], wi[i]};
  return out;
}

double spectral_abscissa(const Eigen::Ref<const Eigen::MatrixXd>& A) { return eigenvalues(A).real().maxCoeff(); }

double spectral_radius(const Eigen::Ref<const Eigen::MatrixXd>& A) { return eigenvalues(A).cwiseAbs().maxCoeff(); }

StabilityMargin stability_margin_of(const Eigen::VectorXcd& lambda, TimeDomain domain, double required_margin) {
  require(lambda.size() >= 1, "eigenvalues: expected at least one eigenvalue");
  require(lambda.allFinite(), "eigenvalues: entries must be finite");
  require(std::isfinite(required_margin), "required_margin: expected a finite number");
  StabilityMargin m;
  if (domain == TimeDomain::kContinuous) {
    m.value = lambda.real().maxCoeff();
    m.margin = -m.value;
  } else {
    m.value = lambda.cwiseAbs().maxCoeff();
    m.margin = 1.0 - m.value;
  }
  m.stable = m.margin > required_margin;
  return m;
}

StabilityMargin stability_margin(const Eigen::Ref<const Eigen::MatrixXd>& A, TimeDomain domain,
                                 double required_margin) {
  return stability_margin_of(eigenvalues(A), domain, required_margin);
}

double hidden_mode_slack(std::complex<double> lambda, double hidden_norm, double balanced_norm, Eigen::Index n) {
  const double eps = std::numeric_limits<double>::epsilon();
  const double rounding = static_cast<double>(n) * eps * balanced_norm;
  return std::max(std::sqrt(eps) * std::max(std::abs(lambda), hidden_norm) + rounding,
                  std::numeric_limits<double>::min());
}

StructureResult is_stabilizable(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                const Eigen::Ref<const Eigen::MatrixXd>& B, TimeDomain domain, double tol) {
  require_square_finite(A, "A");
  require(B.rows() == A.rows() && B.cols() >= 1,
          "B: expected " + std::to_string(A.rows()) + " rows (the rows of A) and at least one column, found " +
              std::to_string(B.rows()) + " x " + std::to_string(B.cols()));
  require(B.allFinite(), "B: entries must be finite (found NaN or Inf)");
  require_tol(tol, "tol");
  return classify(A, B, tol, unstable_depth(domain), "not stabilizable: (A, B) has the uncontrollable");
}

namespace {
void require_output_matrix(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& C) {
  require_square_finite(A, "A");
  require(C.cols() == A.rows() && C.rows() >= 1,
          "C: expected " + std::to_string(A.rows()) + " columns (the rows of A) and at least one row, found " +
              std::to_string(C.rows()) + " x " + std::to_string(C.cols()));
  require(C.allFinite(), "C: entries must be finite (found NaN or Inf)");
}
}  // namespace

StructureResult is_detectable(const Eigen::Ref<const Eigen::MatrixXd>& A,
                              const Eigen::Ref<const Eigen::MatrixXd>& C, TimeDomain domain, double tol) {
  require_output_matrix(A, C);
  require_tol(tol, "tol");
  const Eigen::MatrixXd At = A.transpose(), Ct = C.transpose();
  return classify(At, Ct, tol, unstable_depth(domain), "not detectable: (C, A) has the unobservable");
}

StructureResult is_observable_on_boundary(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                          const Eigen::Ref<const Eigen::MatrixXd>& C, TimeDomain domain,
                                          double boundary_tol, double tol) {
  require_output_matrix(A, C);
  require_tol(tol, "tol");
  require(std::isfinite(boundary_tol) && boundary_tol >= 0, "boundary_tol: expected a finite tolerance >= 0");
  const Eigen::MatrixXd At = A.transpose(), Ct = C.transpose();
  const std::string where = domain == TimeDomain::kContinuous
                                ? "not detectable: (C, A) has the unobservable imaginary-axis"
                                : "not detectable: (C, A) has the unobservable unit-circle";
  return classify(At, Ct, tol, boundary_depth(domain, boundary_tol), where);
}

}  // namespace mcv::verify
