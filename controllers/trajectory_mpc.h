#pragma once
// KinematicTrajectoryModelPredictiveController (issue 10, the original study's task controller for safe pick and
// place): joint-space waypoints planned by Ipopt around the scene's obstacles, re-planned every resolve_period.
//
// The plan: knots q_0 .. q_N (N = num_steps) dt = resolve_period / N apart, q_0 the start (the last plan's
// reference at that time when the arm tracks it within kReplanTrackingTolerance, else the measured position).
// Ipopt solves, over q_1 .. q_N,
//   min   sum_k w_k [ 0.5 |p(q_k) - p*|^2 + 0.5 rotation_weight (3 - tr(R*' R(q_k))) ]
//         (w_k = goal_weight, times terminal_weight at k = N)
//         + smoothness_weight * [ |q_1 - q_0|^2 + sum_k |q_{k+1} - 2 q_k + q_{k-1}|^2 + |q_N - q_{N-1}|^2 ]
//   s.t.  joint position limits (inset by kLimitInset), |q_{k+1} - q_k| <= velocity_fraction * v_max * dt,
//         d_cj(q_k) >= min_distance + margin for every link capsule c (and the carried object while "carrying")
//         and every obstacle j (pairs geometry::SceneCollision does not exempt), k = 1 .. N,
// with p, R the controlled frame (tool_offset on the end-effector frame). One constraint per pair rather than per
// capsule keeps the constraints free of the kinks of a minimum over obstacles. Gradients are exact: J_p' (p - p*),
// the rotation term's -J_w' vex(R R*' - R* R') / 2, and n' J_p at the witness point for each distance. The
// Hessian is the objective's Gauss-Newton approximation (Jp' Jp + rotation_weight Jw' Jw per knot, the smoothness
// term exactly), without the constraints' curvature. Warm start: the last plan shifted to the new
// start time (primal only).
//
// Re-planning happens when there is no plan, resolve_period has passed since the plan's start, or the target or
// the carrying flag changed. A plan that Ipopt did not solve (infeasible, iteration limit, failure) is not used:
// the reference holds the start configuration. The outputs are the plan interpolated linearly at the
// measurement's time: "q_desired", "qdot_desired" (n_arm) and "solve_status" (the last solve: 0 solved, 1
// infeasible, 2 iteration limit, 3 other failure; also in the controller's state, so the run records it).
//
// State (the plan, so that the controller stays a pure function): [plan_start_time, status, carrying,
// target (6), knots ((N + 1) n_arm)]; plan_start_time is -inf before the first plan.
// Ipopt 3.11 is not thread safe (PITFALLS.md): every solve holds one process-wide mutex.

#include <Eigen/Dense>
#include <memory>
#include <string>
#include <vector>

#include "controllers/controller.h"
#include "controllers/model_templates.h"

namespace mcv::controllers {

enum class PlanStatus { kSolved = 0, kInfeasible = 1, kIterationLimit = 2, kFailed = 3 };
const char* to_string(PlanStatus s);  // "solved" | "infeasible" | "iteration_limit" | "failed"

struct TrajectoryMpcOptions {
  Eigen::Vector3d tool_offset = Eigen::Vector3d::Zero();  // controlled frame on the end-effector frame, m
  double resolve_period = 3.0;      // s
  int num_steps = 20;
  double min_distance = 0.03;       // m, d_min
  double margin = 0.01;             // m, extra clearance at the knots (the path between them may cut closer)
  double velocity_fraction = 0.5;   // of the URDF velocity limits
  double goal_weight = 10.0;
  double terminal_weight = 100.0;   // factor on goal_weight at the last knot
  double rotation_weight = 0.1;     // m^2 per unit of (3 - tr(R*' R)) ~ angle^2
  double smoothness_weight = 1.0;   // 1/rad^2
  int max_iterations = 200;
};

// Tolerances of the re-plan start and the joint limits (see above).
inline constexpr double kReplanTrackingTolerance = 0.05;  // rad
inline constexpr double kLimitInset = 0.02;               // rad

// One plan: its knots (N + 1 rows of n_arm), status, Ipopt's iteration count and objective, and the wall time.
struct Plan {
  Eigen::MatrixXd knots;
  PlanStatus status = PlanStatus::kFailed;
  int iterations = 0;
  double objective = 0.0;
  double min_knot_distance = 0.0;  // smallest capsule distance over knots 1..N, m
  double solve_seconds = 0.0;
};

class TrajectoryMpcWorkspace;

class KinematicTrajectoryMpc final : public Controller {
 public:
  // Throws mcv::InputError for a model without obstacles... (an arm model without scene obstacles is allowed:
  // no collision constraints), non-positive periods, steps outside [1, 200], negative distances.
  KinematicTrajectoryMpc(const ArmModel& model, const TrajectoryMpcOptions& options = {});

  static const TemplateInfo& template_info();
  const TemplateInfo& info() const override { return template_info(); }
  std::vector<ResolvedPort> input_ports() const override;
  std::vector<ResolvedPort> output_ports() const override;
  Eigen::VectorXd initial_state() const override;
  std::unique_ptr<ControllerWorkspace> make_workspace() const override;
  ControllerOutput compute(const models::Measurements& y, const PortValues& inputs, const Eigen::VectorXd& state,
                           ControllerWorkspace* workspace) const override;

  // One solve from `start` (n_arm) towards `target` ([rpy, xyz] of the controlled frame), warm-started from
  // `guess` (N + 1 rows, or empty: the start repeated). For tests and benchmarks.
  Plan solve(const Eigen::VectorXd& start, const Eigen::Matrix<double, 6, 1>& target, bool carrying,
             const Eigen::MatrixXd& guess, ControllerWorkspace* workspace) const;

  // The NLP of a solve from `start` at x = [q_1; ...; q_N] (N n_arm), as Ipopt sees it: objective f, its
  // gradient, the constraints g (the N n_arm joint steps, then N x C capsule distances, knot-major) and their
  // Jacobian (dense). For tests of the exact gradients against finite differences.
  struct NlpValues {
    double f = 0.0;
    Eigen::VectorXd gradient, g;
    Eigen::MatrixXd jacobian;
  };
  NlpValues evaluate_nlp(const Eigen::VectorXd& start, const Eigen::Matrix<double, 6, 1>& target, bool carrying,
                         const Eigen::VectorXd& x, ControllerWorkspace* workspace) const;

  const TrajectoryMpcOptions& options() const { return options_; }
  int n_arm() const { return n_arm_; }

 private:
  ArmModel model_;
  TrajectoryMpcOptions options_;
  int n_arm_ = 0;
  Eigen::VectorXd lower_, upper_, max_step_;  // joint bounds, per-knot step bound
};

}  // namespace mcv::controllers
