#pragma once
// CartesianInterpolationController: a task controller that needs no robot model and no task state. It outputs a
// pose path of the end effector as a function of the measured time (Measurements::time), with its twist and its
// progress, for a tracking controller (CartesianStiffnessController, PoseForceController) to follow.
//
// Two kinds of path, chosen by the arguments given:
//   waypoints (k x 6, k >= 2, poses [roll, pitch, yaw, x, y, z]): straight segments between consecutive
//             waypoints in position and the shortest rotation between their orientations, each segment taking an
//             equal share of the progress;
//   arc       (center (3), start_pose (6), angle, axis (3, default world z)): the start pose turned about the axis
//             through center by angle * progress: positions on the circle about the axis, the orientation turning
//             with it (a handle on a door about its hinge).
// Speed profile: progress s(t) = profile((t - start_time) / duration) clipped to [0, 1] ("linear" tau, "cosine"
// (1 - cos(pi tau)) / 2, "minimum_jerk" 10 tau^3 - 15 tau^4 + 6 tau^5), or "knots": progress k / m reached at
// start_time + knot_times[k] (m + 1 increasing times from 0 to duration), between them the monotone cubic
// Hermite interpolation (Fritsch-Butland slopes, zero rate at both ends), so that a path can go slowly where the
// arm needs fast joints for it: the path holds its first pose until start_time and its last from
// start_time + duration on. The twist is the exact time derivative of the pose path
// (rotation first, world frame, about the pose's point).
// Input: "time" (1, optional): the path's clock in s, the measured time when unwired. Outputs: "pose" (6), "twist"
// (6), "progress" (1, s in [0, 1]). Stateless.

#include <Eigen/Dense>
#include <string>

#include "controllers/controller.h"

namespace mcv::controllers {

struct CartesianPath {
  // Exactly one kind: waypoints non-empty (k x 6), or an arc (center and start_pose set).
  Eigen::MatrixXd waypoints;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  Eigen::Matrix<double, 6, 1> start_pose = Eigen::Matrix<double, 6, 1>::Zero();
  double angle = 0.0;  // rad, the arc's total turn (right-handed about axis)
  double duration = 1.0;    // s, > 0
  double start_time = 0.0;  // s, >= 0
  std::string profile = "minimum_jerk";  // linear | cosine | minimum_jerk | knots
  Eigen::VectorXd knot_times;            // profile "knots" only: s, from 0 to duration, increasing
};

class CartesianInterpolationController final : public Controller {
 public:
  // Throws mcv::InputError naming the argument: waypoints not k x 6 with k >= 2, non-finite values, a zero axis,
  // duration not positive, start_time negative, an unknown profile, knot_times with profile "knots" that are
  // not 2 or more increasing times from 0 to duration (or knot_times with another profile).
  explicit CartesianInterpolationController(const CartesianPath& path);

  static const TemplateInfo& template_info();
  const TemplateInfo& info() const override { return template_info(); }
  std::vector<ResolvedPort> input_ports() const override { return {{"time", 1, true}}; }
  std::vector<ResolvedPort> output_ports() const override;
  ControllerOutput compute(const models::Measurements& y, const PortValues& inputs, const Eigen::VectorXd& state,
                           ControllerWorkspace* workspace) const override;

  // The progress s and its rate ds/dt at time t.
  void progress(double t, double& s, double& s_dot) const;
  // The pose [roll, pitch, yaw, x, y, z] and twist [w; v] at progress s moving at rate s_dot.
  void pose_at(double s, double s_dot, Eigen::Matrix<double, 6, 1>& pose, Eigen::Matrix<double, 6, 1>& twist) const;
  const CartesianPath& path() const { return path_; }

 private:
  CartesianPath path_;
  bool arc_ = false;
  Eigen::VectorXd knot_rates_;  // profile "knots": ds/dt at each knot
};

}  // namespace mcv::controllers
