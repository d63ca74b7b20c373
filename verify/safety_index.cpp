#include "verify/safety_index.h"

#include <algorithm>
#include <limits>
#include <cmath>
#include <vector>

#include "core/error.h"

namespace mcv::verify {

void EnergySafetyIndex::validate() const {
  require(std::isfinite(d_min) && d_min > 0.0, "energy safety index: d_min must be finite and > 0");
  require(std::isfinite(n) && n > 0.0, "energy safety index: n must be finite and > 0");
  require(std::isfinite(k) && k >= 0.0, "energy safety index: k must be finite and >= 0");
}

double EnergySafetyIndex::value(double d, double d_dot) const {
  return std::pow(d_min, n) - std::pow(d, n) - k * d_dot;
}

Eigen::Vector2d EnergySafetyIndex::gradient(double d, double /*d_dot*/) const {
  return Eigen::Vector2d(-n * std::pow(d, n - 1.0), -k);
}

SafeControlHalfSpace safe_control_halfspace(const Eigen::Ref<const Eigen::VectorXd>& grad_phi,
                                            const Eigen::Ref<const Eigen::VectorXd>& f,
                                            const Eigen::Ref<const Eigen::MatrixXd>& g, double eta) {
  require(f.size() == grad_phi.size() && g.rows() == grad_phi.size(),
          "safe_control_halfspace: grad_phi (n), f (n) and g (n x m) have inconsistent sizes");
  require(std::isfinite(eta) && eta >= 0.0, "safe_control_halfspace: eta must be finite and >= 0");
  SafeControlHalfSpace h;
  h.L = g.transpose() * grad_phi;
  h.S = -eta - grad_phi.dot(f);
  return h;
}

const char* to_string(FeasibilityStatus s) { return s == FeasibilityStatus::kFeasible ? "feasible" : "infeasible"; }

namespace {
void check_box(const SafeControlHalfSpace& h, const Eigen::Ref<const Eigen::VectorXd>& lo,
               const Eigen::Ref<const Eigen::VectorXd>& hi, const char* where) {
  require(lo.size() == h.L.size() && hi.size() == h.L.size(),
          std::string(where) + ": lo, hi and L must have the same size");
  for (Eigen::Index i = 0; i < lo.size(); ++i)
    require(lo[i] <= hi[i], std::string(where) + ": empty input box (lo[" + std::to_string(i) + "] > hi[" +
                                std::to_string(i) + "])");
}
}  // namespace

FeasibilityResult halfspace_feasibility(const SafeControlHalfSpace& h, const Eigen::Ref<const Eigen::VectorXd>& lo,
                                        const Eigen::Ref<const Eigen::VectorXd>& hi) {
  check_box(h, lo, hi, "halfspace_feasibility");
  FeasibilityResult r;
  r.u_best.resize(h.L.size());
  r.min_Lu = 0.0;
  for (Eigen::Index i = 0; i < h.L.size(); ++i) {
    r.u_best[i] = h.L[i] > 0.0 ? lo[i] : hi[i];
    r.min_Lu += std::min(h.L[i] * lo[i], h.L[i] * hi[i]);
  }
  r.slack = h.S - r.min_Lu;
  r.status = r.slack >= 0.0 ? FeasibilityStatus::kFeasible : FeasibilityStatus::kInfeasible;
  return r;
}

SafeProjection project_safe_control(const Eigen::Ref<const Eigen::VectorXd>& u_nominal, const SafeControlHalfSpace& h,
                                    const Eigen::Ref<const Eigen::VectorXd>& lo,
                                    const Eigen::Ref<const Eigen::VectorXd>& hi) {
  check_box(h, lo, hi, "project_safe_control");
  require(u_nominal.size() == h.L.size(), "project_safe_control: u_nominal must have the size of L");
  const Eigen::Index m = h.L.size();
  auto u_of = [&](double lambda) {
    return Eigen::VectorXd((u_nominal - lambda * h.L).cwiseMax(lo).cwiseMin(hi));
  };
  SafeProjection p;
  const FeasibilityResult feas = halfspace_feasibility(h, lo, hi);
  if (feas.status == FeasibilityStatus::kInfeasible) {
    p.u = feas.u_best;
    return p;
  }
  p.status = FeasibilityStatus::kFeasible;
  p.u = u_of(0.0);
  if (h.L.dot(p.u) <= h.S) return p;
  // Breakpoints where a coordinate of u_nom - lambda L reaches its bound; between them L u(lambda) is linear.
  std::vector<double> bps{0.0};
  for (Eigen::Index i = 0; i < m; ++i) {
    if (h.L[i] == 0.0) continue;
    for (double b : {lo[i], hi[i]}) {
      const double lam = (u_nominal[i] - b) / h.L[i];
      if (lam > 0.0 && std::isfinite(lam)) bps.push_back(lam);
    }
  }
  std::sort(bps.begin(), bps.end());
  bps.erase(std::unique(bps.begin(), bps.end()), bps.end());
  double lam_a = 0.0, val_a = h.L.dot(u_of(0.0));
  for (std::size_t k = 1; k <= bps.size(); ++k) {
    const double lam_b = k < bps.size() ? bps[k] : std::numeric_limits<double>::infinity();
    const double val_b = std::isfinite(lam_b) ? h.L.dot(u_of(lam_b)) : feas.min_Lu;
    if (val_b <= h.S) {
      double lam = lam_a;
      if (std::isfinite(lam_b) && val_a != val_b) lam = lam_a + (val_a - h.S) * (lam_b - lam_a) / (val_a - val_b);
      else if (!std::isfinite(lam_b)) lam = lam_a;  // constant beyond the last breakpoint: val_a == min_Lu <= S
      p.multiplier = lam;
      p.u = u_of(lam);
      p.active = true;
      return p;
    }
    lam_a = lam_b;
    val_a = val_b;
  }
  p.u = feas.u_best;
  p.active = true;
  return p;
}

}  // namespace mcv::verify
