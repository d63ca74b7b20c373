#include "verify/semistability.h"

#include <cmath>
#include <complex>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "core/io.h"

namespace mcv::verify {

Obligation check_plant_semistability(const ClosedLoop& loop, const Eigen::VectorXd& x_eq,
                                            const SemistabilityOptions& options) {
  require(std::isfinite(options.neutral_tol) && options.neutral_tol > 0.0 && options.neutral_tol < 0.5,
          "check_plant_semistability: option \"neutral_tol\" must be in (0, 0.5), got " +
              std::to_string(options.neutral_tol));
  require(std::isfinite(options.tangent_step) && options.tangent_step > 0.0,
          "check_plant_semistability: option \"tangent_step\" must be positive and finite, got " +
              std::to_string(options.tangent_step));
  Obligation ob = check_plant_stability(loop, x_eq, options.stability);
  if (ob.status != ObligationStatus::kRefuted) return ob;
  const auto start = std::chrono::steady_clock::now();
  const double margin = options.stability.margin;
  const bool sampled = loop.time_model() == TimeModel::kSampledData;
  const Obligation strict = ob;

  // (1) + (3) on the one-period map.
  const Eigen::MatrixXd Phi = matrix_from_json(ob.evidence.at("Phi"), "evidence.Phi");
  const Eigen::EigenSolver<Eigen::MatrixXd> es(Phi);
  const Eigen::VectorXcd lambda = es.eigenvalues();
  std::vector<Eigen::Index> neutral;
  double rho_t = 0.0;
  for (Eigen::Index i = 0; i < lambda.size(); ++i) {
    if (std::abs(lambda[i] - 1.0) <= options.neutral_tol)
      neutral.push_back(i);
    else
      rho_t = std::max(rho_t, std::abs(lambda[i]));
  }
  if (neutral.empty() || !(rho_t < 1.0 - margin)) return strict;  // a genuine instability: verify's refutation
  const int d = static_cast<int>(neutral.size());
  Eigen::MatrixXd V(Phi.rows(), d);
  for (int j = 0; j < d; ++j) {
    V.col(j) = es.eigenvectors().col(neutral[static_cast<std::size_t>(j)]).real();
    V.col(j).normalize();
  }
  if (d > 1) {
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(V);
    if (svd.singularValues().minCoeff() < 1e-6) return strict;  // Jordan block at 1: polynomial drift
  }
  double alpha_t = -INFINITY;
  if (sampled) {
    const Eigen::MatrixXd A_cl = matrix_from_json(ob.evidence.at("A_c"), "evidence.A_c") +
                                 matrix_from_json(ob.evidence.at("B_c"), "evidence.B_c") *
                                     matrix_from_json(ob.evidence.at("K_x"), "evidence.K_x");
    const Eigen::VectorXcd mu = A_cl.eigenvalues();
    int d_c = 0;
    for (Eigen::Index i = 0; i < mu.size(); ++i) {
      if (std::abs(mu[i]) <= options.neutral_tol / loop.period())
        ++d_c;
      else
        alpha_t = std::max(alpha_t, mu[i].real());
    }
    if (d_c != d || !(alpha_t < -margin)) return strict;
  }

  // (2) tangency: an equilibrium other than x_eq along each neutral direction.
  const double h = options.tangent_step * std::max(1.0, x_eq.lpNorm<Eigen::Infinity>());
  Json modes = Json::array();
  auto worker = loop.clone();
  std::string failure;
  for (int j = 0; j < d; ++j) {
    Eigen::VectorXd v = V.col(j);
    Eigen::Index imax = 0;
    v.cwiseAbs().maxCoeff(&imax);
    if (v[imax] < 0) v = -v;
    const EquilibriumResult eq =
        find_equilibrium(*worker, x_eq + h * v, options.equilibrium, options.stability.t);
    const double offset = eq.x.size() == x_eq.size() ? v.dot(eq.x - x_eq) : NAN;
    const std::complex<double> l = lambda[neutral[static_cast<std::size_t>(j)]];
    modes.push_back(Json{{"eigenvalue", {l.real(), l.imag()}},
                         {"direction", vector_to_json(v)},
                         {"equilibrium_status", to_string(eq.status)},
                         {"equilibrium", eq.x.size() ? vector_to_json(eq.x) : Json(nullptr)},
                         {"offset", std::isfinite(offset) ? Json(offset) : Json(nullptr)},
                         {"step", h},
                         {"residual", std::isfinite(eq.residual) ? Json(eq.residual) : Json(nullptr)}});
    if (failure.empty() && eq.status != EquilibriumStatus::kConverged) {
      failure = "no equilibrium found along neutral mode " + std::to_string(j) + " (" +
                to_string(eq.status) + ": " + eq.message + ")";
    } else if (failure.empty() && !(offset >= 0.5 * h)) {
      failure = "neutral mode " + std::to_string(j) + " is not tangent to a set of equilibria (the equilibrium "
                "found from x_eq + h v is offset by " + std::to_string(offset) + " along v, h = " +
                std::to_string(h) + ")";
    }
  }
  ob.evidence["strict"] = Json{{"status", to_string(strict.status)}, {"message", strict.message}};
  ob.evidence["neutral_modes"] = modes;
  ob.evidence["transversal_spectral_radius"] = rho_t;
  if (sampled) ob.evidence["transversal_spectral_abscissa"] = alpha_t;
  ob.settings["neutral_tol"] = options.neutral_tol;
  ob.settings["tangent_step"] = options.tangent_step;
  ob.settings["equilibrium_tol"] = options.equilibrium.tol;
  ob.counterexample.reset();
  if (!failure.empty()) {
    ob.status = ObligationStatus::kInconclusive;
    ob.message = "not asymptotically stable (" + strict.message + ") and semistability not shown: " + failure;
  } else {
    ob.status = ObligationStatus::kCertified;
    std::ostringstream m;
    m << "semistable: x_eq lies on a " << d << "-dimensional manifold of equilibria (eigenvalue 1 of Phi, "
      << "semisimple, tangent to it); transversal spectral radius " << rho_t;
    if (sampled) m << ", transversal continuous abscissa " << alpha_t;
    ob.message = m.str();
  }
  ob.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return ob;
}

}  // namespace mcv::verify
