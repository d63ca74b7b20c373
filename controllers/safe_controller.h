#pragma once
// SafeController (issue 10): the safe set algorithm on joint torques around an inner joint-space tracking law.
//
// Per capsule-obstacle pair (geometry::SceneCollision's pairs; the carried object's while "carrying") the safety
// index phi = d_min^2 - d |d| - k d_dot, with d the signed distance, d_dot = grad d . qdot (grad d = n' J_p): the
// signed square, since with d^2 a penetration deeper than d_min would count as safe (d >= 0: the original's
// d_min^2 - d^2 - k d_dot). The
// inner law is JointStiffnessController's (gravity and Coriolis compensation plus a joint PD towards q_desired,
// qdot_desired), giving the nominal torque tau0. Every pair with phi >= -margin is active and must satisfy
// phi_dot <= -eta; a pair below that level may let phi rise at most to -margin within one control period,
// phi_dot <= (-margin - phi) / period (in sampled data phi has relative degree one in the torque: one period of
// a saturated nominal torque on the light wrist raised phi by 0.013 m^2 on the pick-and-place run, so an
// activation threshold alone is crossed between ticks); pairs more than `lookahead` below it are left out. With
// qddot = M^-1 (tau - h) (h = b + D qdot: bias and joint damping) and d_ddot = grad d . qddot + c each is the
// half-space
//     -k grad d M^-1 tau <= r + 2 |d| d_dot + k c - k grad d M^-1 h      (r = -eta, or the one-period rate),
// c = qdot' (Hessian of d) qdot, by a central difference of grad d . qdot along qdot (kCurvatureStep of joint
// motion). The torque is the projection of tau0 onto those half-spaces and the effort limits in the metric of the
// mass matrix, min (tau - tau0)' M^-1 (tau - tau0), i.e. the smallest change of the joint accelerations in the
// kinetic-energy norm (solve_small_qp, tested against CGAL's exact solutions). When that set is empty the torque
// is tau0 and filter_status says so.
// Outputs: "tau" (n_arm), "safety_index" (max phi over the pairs, m^2), "filter_status" (0 the nominal torque
// satisfied every constraint, 1 projected, 2 infeasible: the nominal torque passed on). Needs a model whose scene has no object joints.

#include <Eigen/Dense>
#include <memory>
#include <string>
#include <vector>

#include "controllers/arm_controllers.h"

namespace mcv::geometry {
class CollisionWorld;
}

namespace mcv::controllers {

struct SafeControllerOptions {
  double min_distance = 0.03;  // m, d_min
  double safety_gain = 0.1;    // k, s m (the original's index 100 (0.02^2 - d^2) - 10 d_dot has k = 0.1)
  double eta = 1e-3;           // m^2/s
  double margin = 1e-3;        // m^2: pairs with phi >= -margin are constrained
  double period = 1e-3;        // s, the control period
  double lookahead = 0.2;      // m^2: pairs with phi below -margin - lookahead are left out
  JointStiffnessGains inner;   // the tracking law's gains (empty: JointStiffnessController's defaults)
};

// rad of joint motion (largest joint) for the curvature term's central difference: FCL's witness points carry
// ~1e-6 m of noise, which turns into ~1e-4 of noise in grad d . qdot; over 2e-3 rad that is ~0.05 m/s^2 in c,
// against an O(step^2) truncation.
inline constexpr double kCurvatureStep = 1e-3;

// One tick's safety data (for tests and the report's phi plot).
struct SafetyTerms {
  double max_phi = -INFINITY;
  int active = 0;
  int status = 0;  // as filter_status
};

// The constraint set the controller projects onto at one state, without the effort limits: one half-space
// rows.row(i) tau <= bounds[i] per constrained pair (phi >= -margin - lookahead), in the order of pairs.
struct SafeSet {
  struct Pair {
    std::string link, obstacle;  // capsule label, obstacle name
    double distance = 0.0;       // m
    double phi = 0.0;            // m^2
    bool active = false;         // phi >= -margin: phi_dot <= -eta; else the one-period rate
  };
  Eigen::MatrixXd rows;          // constrained pairs x n_arm
  Eigen::VectorXd bounds;
  std::vector<Pair> pairs;       // the constrained pairs (rows' order)
  double max_phi = -INFINITY;    // over every pair, constrained or not (-d_min^2 without obstacles)
  Eigen::VectorXd effort;        // the effort limits the controller clips at (n_arm)
};

class SafeController final : public Controller {
 public:
  // Throws mcv::InputError for a model with object joints or bad options.
  SafeController(const ArmModel& model, const SafeControllerOptions& options = {});

  static const TemplateInfo& template_info();
  const TemplateInfo& info() const override { return template_info(); }
  std::vector<ResolvedPort> input_ports() const override;
  std::vector<ResolvedPort> output_ports() const override;
  std::unique_ptr<ControllerWorkspace> make_workspace() const override;
  ControllerOutput compute(const models::Measurements& y, const PortValues& inputs, const Eigen::VectorXd& state,
                           ControllerWorkspace* workspace) const override;
  const SafeControllerOptions& options() const { return options_; }
  const ArmModel& model() const { return model_; }

  // The safe set at plant state (q, qdot) of the model's plant in `workspace` (one of make_workspace()'s), with
  // the carried object's world when `carrying`: what compute() projects onto there (the plant is left at the
  // state). For the safety obligations (exec/obligations/safety_feasibility.cpp).
  SafeSet safe_set_at(const Eigen::VectorXd& q, const Eigen::VectorXd& qdot, bool carrying,
                      ControllerWorkspace* workspace) const;
  // The largest phi over every pair at (q, qdot) (SafeSet::max_phi without the constraint rows: distances and
  // gradients only); with `min_distance`, also the smallest signed distance over the pairs (INFINITY without any).
  double max_phi_at(const Eigen::VectorXd& q, const Eigen::VectorXd& qdot, bool carrying,
                    ControllerWorkspace* workspace, double* min_distance = nullptr) const;

 private:
  ArmModel model_;
  SafeControllerOptions options_;
  JointStiffnessController inner_;
  int n_arm_ = 0;
  // phi of a pair at distance d moving at d_dot.
  double phi(double d, double d_dot) const;
  // The safe set at the workspace plant's current state.
  SafeSet safe_set(models::Plant& plant, const geometry::CollisionWorld& world) const;
  Eigen::VectorXd effort_;
};

}  // namespace mcv::controllers
