#include "verify/linearize.h"

#include <unsupported/Eigen/MatrixFunctions>

#include <cmath>
#include <limits>

#include "core/error.h"

namespace mcv::verify {

double central_difference_step(double xi) {
  return std::cbrt(std::numeric_limits<double>::epsilon()) * std::max(1.0, std::abs(xi));
}

Eigen::MatrixXd central_difference_jacobian(const std::function<void(const double* x, double* y)>& f, int rows,
                                            const Eigen::Ref<const Eigen::VectorXd>& x) {
  const Eigen::Index n = x.size();
  Eigen::MatrixXd J(rows, n);
  Eigen::VectorXd xp = x, yp(rows), ym(rows);
  for (Eigen::Index j = 0; j < n; ++j) {
    const double xj = x[j];
    const double h = central_difference_step(xj);
    // The step actually taken (xj + h) - (xj - h) is representable exactly only up to rounding: use it.
    const double xplus = xj + h, xminus = xj - h;
    xp[j] = xplus;
    f(xp.data(), yp.data());
    xp[j] = xminus;
    f(xp.data(), ym.data());
    xp[j] = xj;
    if (!yp.allFinite() || !ym.allFinite())
      throw NumericalError("central differences: non-finite function value near coordinate " + std::to_string(j));
    J.col(j) = (yp - ym) / (xplus - xminus);
  }
  return J;
}

ContinuousLinearization linearize_continuous(ClosedLoop& loop, const Eigen::Ref<const Eigen::VectorXd>& x,
                                             double t) {
  require(loop.time_model() == TimeModel::kContinuous, "linearize_continuous: the loop is not continuous");
  const int n = loop.state_dimension();
  require(x.size() == n, "linearize_continuous: x has the wrong size");
  ContinuousLinearization out;
  out.F0.resize(n);
  loop.rhs(t, x.data(), nullptr, out.F0.data());
  out.A = central_difference_jacobian([&](const double* z, double* y) { loop.rhs(t, z, nullptr, y); }, n, x);
  return out;
}

void zoh_discretization(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B,
                        double T, Eigen::MatrixXd& A_d, Eigen::MatrixXd& B_d) {
  const Eigen::Index n = A.rows(), m = B.cols();
  require(A.cols() == n && B.rows() == n, "zoh_discretization: A must be n x n and B n x m");
  require(std::isfinite(T) && T > 0.0, "zoh_discretization: T must be finite and > 0");
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + m, n + m);
  M.topLeftCorner(n, n) = A * T;
  M.topRightCorner(n, m) = B * T;
  const Eigen::MatrixXd E = M.exp();
  A_d = E.topLeftCorner(n, n);
  B_d = E.topRightCorner(n, m);
}

SampledDataLinearization linearize_sampled_data(ClosedLoop& loop, const Eigen::Ref<const Eigen::VectorXd>& x,
                                                double t) {
  require(loop.time_model() == TimeModel::kSampledData, "linearize_sampled_data: the loop is not sampled-data");
  const int n = loop.state_dimension(), m = loop.input_dimension();
  require(x.size() == n, "linearize_sampled_data: x has the wrong size");
  SampledDataLinearization out;
  out.T = loop.period();
  out.u0.resize(m);
  loop.control(t, x.data(), out.u0.data());
  out.f0.resize(n);
  loop.rhs(t, x.data(), out.u0.data(), out.f0.data());
  out.A_c = central_difference_jacobian([&](const double* z, double* y) { loop.rhs(t, z, out.u0.data(), y); }, n, x);
  out.B_c = central_difference_jacobian([&](const double* v, double* y) { loop.rhs(t, x.data(), v, y); }, n, out.u0);
  out.K_x = central_difference_jacobian([&](const double* z, double* v) { loop.control(t, z, v); }, m, x);
  zoh_discretization(out.A_c, out.B_c, out.T, out.A_d, out.B_d);
  out.Phi = out.A_d + out.B_d * out.K_x;
  out.A_cl = out.A_c + out.B_c * out.K_x;
  return out;
}

Eigen::VectorXd period_map(ClosedLoop& loop, const Eigen::Ref<const Eigen::VectorXd>& x, double t,
                           const IntegratorOptions& options) {
  const int n = loop.state_dimension();
  require(x.size() == n, "period_map: x has the wrong size");
  if (loop.time_model() == TimeModel::kDiscrete) {
    Eigen::VectorXd y(n);
    loop.step(t, x.data(), y.data());
    return y;
  }
  require(loop.time_model() == TimeModel::kSampledData, "period_map: the loop is continuous (no period)");
  static const std::vector<Event> kNoEvents;
  TrajectoryIntegrator integrator(loop, kNoEvents, options);
  const TrajectoryResult r = integrator.run(x, t, t + loop.period());
  if (r.status != TrajectoryStatus::kCompleted)
    throw NumericalError("period map: integration over one period failed: " + r.message);
  return r.x_end;
}

Eigen::MatrixXd period_map_jacobian(ClosedLoop& loop, const Eigen::Ref<const Eigen::VectorXd>& x, double t,
                                    const IntegratorOptions& options) {
  const int n = loop.state_dimension();
  if (loop.time_model() == TimeModel::kDiscrete)
    return central_difference_jacobian([&](const double* z, double* y) { loop.step(t, z, y); }, n, x);
  require(loop.time_model() == TimeModel::kSampledData, "period_map_jacobian: the loop is continuous (no period)");
  static const std::vector<Event> kNoEvents;
  TrajectoryIntegrator integrator(loop, kNoEvents, options);
  return central_difference_jacobian(
      [&](const double* z, double* y) {
        const TrajectoryResult r = integrator.run(Eigen::Map<const Eigen::VectorXd>(z, n), t, t + loop.period());
        if (r.status != TrajectoryStatus::kCompleted)
          throw NumericalError("period map Jacobian: integration failed: " + r.message);
        Eigen::Map<Eigen::VectorXd>(y, n) = r.x_end;
      },
      n, x);
}

Eigen::MatrixXd local_stability_matrix(ClosedLoop& loop, const Eigen::Ref<const Eigen::VectorXd>& x, double t) {
  switch (loop.time_model()) {
    case TimeModel::kContinuous: return linearize_continuous(loop, x, t).A;
    case TimeModel::kSampledData: return linearize_sampled_data(loop, x, t).Phi;
    case TimeModel::kDiscrete:
      return central_difference_jacobian([&](const double* z, double* y) { loop.step(t, z, y); },
                                         loop.state_dimension(), x);
  }
  throw std::logic_error("local_stability_matrix: unknown time model");
}

const char* to_string(EquilibriumStatus s) {
  switch (s) {
    case EquilibriumStatus::kConverged: return "converged";
    case EquilibriumStatus::kNotConverged: return "not_converged";
    case EquilibriumStatus::kSingular: return "singular";
  }
  return "unknown";
}

EquilibriumResult find_equilibrium(ClosedLoop& loop, const Eigen::Ref<const Eigen::VectorXd>& x0,
                                   const EquilibriumOptions& options, double t) {
  const int n = loop.state_dimension();
  require(x0.size() == n, "find_equilibrium: x0 has the wrong size");
  Eigen::VectorXd u(std::max(loop.input_dimension(), 0));
  auto residual = [&](const double* x, double* r) {
    switch (loop.time_model()) {
      case TimeModel::kContinuous: loop.rhs(t, x, nullptr, r); break;
      case TimeModel::kSampledData:
        loop.control(t, x, u.data());
        loop.rhs(t, x, u.data(), r);
        break;
      case TimeModel::kDiscrete:
        loop.step(t, x, r);
        for (int i = 0; i < n; ++i) r[i] -= x[i];
        break;
    }
  };
  EquilibriumResult out;
  out.x = x0;
  Eigen::VectorXd r(n), trial(n), rt(n);
  residual(out.x.data(), r.data());
  out.residual = r.lpNorm<Eigen::Infinity>();
  for (out.iterations = 0; out.iterations < options.max_iterations; ++out.iterations) {
    if (!std::isfinite(out.residual)) {
      out.message = "residual is not finite";
      return out;
    }
    if (out.residual <= options.tol) {
      out.status = EquilibriumStatus::kConverged;
      return out;
    }
    const Eigen::MatrixXd J = central_difference_jacobian(residual, n, out.x);
    Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(J);
    const Eigen::VectorXd dx = cod.solve(-r);
    if (!dx.allFinite() || dx.squaredNorm() == 0.0) {
      out.status = EquilibriumStatus::kSingular;
      out.message = "Newton step is zero or not finite (Jacobian rank " + std::to_string(cod.rank()) + ")";
      return out;
    }
    double alpha = 1.0;
    bool improved = false;
    for (int b = 0; b <= options.max_backtracks; ++b, alpha *= 0.5) {
      trial = out.x + alpha * dx;
      residual(trial.data(), rt.data());
      const double nr = rt.lpNorm<Eigen::Infinity>();
      if (std::isfinite(nr) && nr < out.residual) {
        out.x = trial;
        r = rt;
        out.residual = nr;
        improved = true;
        break;
      }
    }
    if (!improved) {
      out.status = cod.rank() < n ? EquilibriumStatus::kSingular : EquilibriumStatus::kNotConverged;
      out.message = "no decrease of the residual along the damped Newton direction";
      return out;
    }
  }
  out.status = out.residual <= options.tol ? EquilibriumStatus::kConverged : EquilibriumStatus::kNotConverged;
  if (out.status != EquilibriumStatus::kConverged) out.message = "iteration limit reached";
  return out;
}

}  // namespace mcv::verify
