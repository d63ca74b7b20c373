#pragma once
// Safety indices and the safe-control set they induce.
//
// The safe set is {phi <= 0}. The energy-function form (safe set algorithm, Liu & Tomizuka) of a distance d >= 0
// to an obstacle and its rate d_dot is
//     phi(d, d_dot) = d_min^n - d^n - k d_dot,   n > 0, k >= 0,
// with gradient (d phi/d d, d phi/d d_dot) = (-n d^(n-1), -k). For control-affine dynamics x' = f(x) + g(x) u
// (f: n, g: n x m) the condition phi_dot <= -eta reads grad(phi)' (f + g u) <= -eta, i.e. the half-space
//     L u <= S,   L = grad(phi)' g (1 x m),   S = -eta - grad(phi)' f.
// Under box limits lo <= u <= hi it is feasible iff min over the box of L u = sum_i min(L_i lo_i, L_i hi_i) <= S.

#include <Eigen/Dense>
#include <string>

#include "core/io.h"

namespace mcv::verify {

struct EnergySafetyIndex {
  double d_min = 0.0;   // smallest allowed distance (> 0)
  double n = 1.0;       // exponent (> 0)
  double k = 0.0;       // velocity gain (>= 0)
  // Throws InputError naming the parameter when d_min <= 0, n <= 0, k < 0 or any is not finite.
  void validate() const;
  double value(double d, double d_dot) const;
  // (d phi / d d, d phi / d d_dot). d must be > 0 when n < 1.
  Eigen::Vector2d gradient(double d, double d_dot) const;
};

// L u <= S.
struct SafeControlHalfSpace {
  Eigen::VectorXd L;   // m
  double S = 0.0;
};
// grad_phi (n), f (n), g (n x m), eta >= 0. Throws InputError on inconsistent sizes.
SafeControlHalfSpace safe_control_halfspace(const Eigen::Ref<const Eigen::VectorXd>& grad_phi,
                                            const Eigen::Ref<const Eigen::VectorXd>& f,
                                            const Eigen::Ref<const Eigen::MatrixXd>& g, double eta);

enum class FeasibilityStatus { kFeasible, kInfeasible };
const char* to_string(FeasibilityStatus s);  // "feasible", "infeasible"
struct FeasibilityResult {
  FeasibilityStatus status = FeasibilityStatus::kInfeasible;
  double min_Lu = NAN;     // min over the box of L u
  double slack = NAN;      // S - min_Lu (>= 0 iff feasible)
  Eigen::VectorXd u_best;  // a minimiser of L u over the box (lo_i where L_i > 0, hi_i where L_i < 0)
};
// Throws InputError when lo, hi, L sizes differ or lo_i > hi_i.
FeasibilityResult halfspace_feasibility(const SafeControlHalfSpace& h, const Eigen::Ref<const Eigen::VectorXd>& lo,
                                        const Eigen::Ref<const Eigen::VectorXd>& hi);

// argmin ||u - u_nom||^2 subject to L u <= S and lo <= u <= hi. KKT: u(lambda) = clip(u_nom - lambda L, lo, hi),
// lambda >= 0, and L u(lambda) is continuous, piecewise linear and non-increasing in lambda; lambda = 0 when
// u(0) satisfies the half-space, otherwise the exact root of L u(lambda) = S found on the sorted breakpoints.
// kInfeasible (u = the box minimiser of L u) when the constraint set is empty.
struct SafeProjection {
  FeasibilityStatus status = FeasibilityStatus::kInfeasible;
  Eigen::VectorXd u;
  double multiplier = 0.0;   // lambda
  bool active = false;       // the half-space constraint binds
};
SafeProjection project_safe_control(const Eigen::Ref<const Eigen::VectorXd>& u_nominal, const SafeControlHalfSpace& h,
                                    const Eigen::Ref<const Eigen::VectorXd>& lo,
                                    const Eigen::Ref<const Eigen::VectorXd>& hi);

}  // namespace mcv::verify
