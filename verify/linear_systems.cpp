#include "verify/linear_systems.h"

#include <lapacke.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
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

// Is lambda in the closed unstable region, widened by `slack` towards the stable side?
bool outside_stable_region(std::complex<double> lambda, TimeDomain domain, double slack) {
  if (domain == TimeDomain::kContinuous) return lambda.real() >= -slack * std::max(1.0, std::abs(lambda));
  return std::abs(lambda) >= 1.0 - slack;
}

bool near_boundary(std::complex<double> lambda, TimeDomain domain, double boundary_tol) {
  if (domain == TimeDomain::kContinuous)
    return std::abs(lambda.real()) <= boundary_tol * std::max(1.0, std::abs(lambda));
  return std::abs(std::abs(lambda) - 1.0) <= boundary_tol;
}

// Smallest singular value of [A - lambda I, B] (n x (n + m), complex).
double pbh_sigma_min(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B,
                     std::complex<double> lambda) {
  const Eigen::Index n = A.rows();
  Eigen::MatrixXcd M(n, n + B.cols());
  M.leftCols(n) = A.cast<std::complex<double>>();
  M.leftCols(n).diagonal().array() -= lambda;
  M.rightCols(B.cols()) = B.cast<std::complex<double>>();
  // The n singular values of the wide M are those of the tall M^H; the smallest measures the rank gap.
  Eigen::JacobiSVD<Eigen::MatrixXcd> svd(M.adjoint());
  return svd.singularValues().minCoeff();
}

// Shared PBH loop; `candidate` picks the eigenvalues that must pass.
template <typename Candidate>
PbhResult pbh(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B,
              double tol, Candidate candidate, const char* what) {
  const double scale = std::max(1.0, std::hypot(A.norm(), B.norm()));
  const Eigen::VectorXcd lambda = eigenvalues(A);
  PbhResult worst;
  for (Eigen::Index i = 0; i < lambda.size(); ++i) {
    if (!candidate(lambda(i))) continue;
    if (lambda(i).imag() < 0) continue;  // its conjugate gives the same singular values
    const double s = pbh_sigma_min(A, B, lambda(i)) / scale;
    if (s <= tol && (worst.holds || s < worst.sigma_rel)) {
      worst.holds = false;
      worst.eigenvalue = lambda(i);
      worst.sigma_rel = s;
    }
  }
  if (!worst.holds) {
    char buf[160];
    std::snprintf(buf, sizeof buf, " (relative PBH singular value %.3g <= tolerance %.3g)", worst.sigma_rel, tol);
    worst.message = std::string(what) + " eigenvalue " + format_complex(worst.eigenvalue) + buf;
  }
  return worst;
}

void require_tol(double tol, const char* name) {
  require(std::isfinite(tol) && tol > 0, std::string(name) + ": expected a finite positive tolerance");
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

PbhResult is_stabilizable(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B,
                          TimeDomain domain, double tol) {
  require_square_finite(A, "A");
  require(B.rows() == A.rows() && B.cols() >= 1,
          "B: expected " + std::to_string(A.rows()) + " rows (the rows of A) and at least one column, found " +
              std::to_string(B.rows()) + " x " + std::to_string(B.cols()));
  require(B.allFinite(), "B: entries must be finite (found NaN or Inf)");
  require_tol(tol, "tol");
  // Widen the unstable region by the tolerance so that a mode at the boundary, computed slightly inside, is tested.
  return pbh(A, B, tol, [&](std::complex<double> l) { return outside_stable_region(l, domain, tol); },
             "not stabilizable: (A, B) has the uncontrollable");
}

PbhResult is_detectable(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& C,
                        TimeDomain domain, double tol) {
  require_square_finite(A, "A");
  require(C.cols() == A.rows() && C.rows() >= 1,
          "C: expected " + std::to_string(A.rows()) + " columns (the rows of A) and at least one row, found " +
              std::to_string(C.rows()) + " x " + std::to_string(C.cols()));
  require(C.allFinite(), "C: entries must be finite (found NaN or Inf)");
  require_tol(tol, "tol");
  const Eigen::MatrixXd At = A.transpose(), Ct = C.transpose();
  return pbh(At, Ct, tol, [&](std::complex<double> l) { return outside_stable_region(l, domain, tol); },
             "not detectable: (C, A) has the unobservable");
}

PbhResult is_observable_on_boundary(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                    const Eigen::Ref<const Eigen::MatrixXd>& C, TimeDomain domain,
                                    double boundary_tol, double tol) {
  require_square_finite(A, "A");
  require(C.cols() == A.rows() && C.rows() >= 1,
          "C: expected " + std::to_string(A.rows()) + " columns (the rows of A) and at least one row, found " +
              std::to_string(C.rows()) + " x " + std::to_string(C.cols()));
  require(C.allFinite(), "C: entries must be finite (found NaN or Inf)");
  require_tol(tol, "tol");
  require(std::isfinite(boundary_tol) && boundary_tol >= 0, "boundary_tol: expected a finite tolerance >= 0");
  const Eigen::MatrixXd At = A.transpose(), Ct = C.transpose();
  const char* where = domain == TimeDomain::kContinuous ? "not detectable: (C, A) has the unobservable imaginary-axis"
                                                        : "not detectable: (C, A) has the unobservable unit-circle";
  return pbh(At, Ct, tol, [&](std::complex<double> l) { return near_boundary(l, domain, boundary_tol); }, where);
}

}  // namespace mcv::verify
