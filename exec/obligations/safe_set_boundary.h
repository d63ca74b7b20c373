#pragma once
// The boundary layer of a SafeController's safe set, the states safety_feasibility and safety_invariance draw:
//   B = {(q, qdot, carrying) : q in the joint box, |qdot_i| <= kVelocityFraction v_max_i, -margin <= max phi <= 0,
//        every capsule-obstacle distance >= 0}
// (no capsule inside an obstacle: the arm cannot be there, and inside a thin obstacle such as the table slab the
// signed distance's witness flips between faces, so phi jumps; such states are not in the claim's set)
// uniform, by rejection from the box, with the joint box the URDF's position limits ([-pi, pi] for continuous
// joints), carrying 0 or 1 with equal probability when the scene carries an object and the claim counts it (its
// capsule then joins the arm; else 0), phi the controller's own index over every capsule-obstacle pair
// (SafeController::max_phi_at): every state of B has an active pair and none outside the safe set. Coordinates
// [q (n_arm), qdot (n_arm), carrying]. Thread safe (one controller workspace behind a mutex). A state not drawn
// within kMaxDraws rejection draws is all NaN (the claim reports the sample as not evaluated).

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "controllers/safe_controller.h"
#include "exec/obligation.h"
#include "exec/sampled_obligation.h"
#include "verify/sampling.h"

namespace mcv::exec {

// The design's tracking controller as a SafeController, or null with `problem` saying what it is instead (the
// safety obligations' claims are about that controller's own index and constraint set).
const controllers::SafeController* safe_controller_of(const CertificationContext& c, std::string& problem);

// The outcome of a sample BoundarySet could not draw (all NaN): not evaluated, and why.
SampleOutcome undrawn_boundary_state();

inline constexpr double kVelocityFraction = 0.5;  // of the URDF velocity limits (the MPC's default step bound)
inline constexpr int kMaxDraws = 200000;

class BoundarySet final : public verify::Set {
 public:
  // `plant`: the controller's model plant (joint limits); carries: the scene carries an object; count_carrying:
  // whether the carrying coordinate is drawn (else always 0).
  BoundarySet(const controllers::SafeController& c, const models::Plant& plant, bool carries, bool count_carrying);
  int dimension() const override { return 2 * n_ + 1; }
  // max phi's distance inside [-margin, 0] and the smallest distance (negative outside), or the box's when outside
  // it.
  double margin(const double* x) const override;
  void sample(Rng& rng, double* x) const override;
  double sampling_volume() const override { return (hi_.head(2 * n_) - lo_.head(2 * n_)).prod(); }
  bool in_sampling_region(const double* x) const override { return box_margin(x) >= 0.0; }
  void bounding_box(Eigen::VectorXd& lo, Eigen::VectorXd& hi) const override {
    lo = lo_;
    hi = hi_;
  }
  std::unique_ptr<Set> clone() const override;
  Json to_json() const override;

 private:
  double box_margin(const double* x) const;
  double max_phi(const double* x, double* min_distance = nullptr) const;

  const controllers::SafeController& c_;
  bool carries_;
  int n_;
  Eigen::VectorXd lo_, hi_;
  std::vector<std::string> coordinates_;
  mutable std::mutex mutex_;
  std::unique_ptr<controllers::ControllerWorkspace> ws_;
};

}  // namespace mcv::exec
