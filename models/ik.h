#pragma once
// Inverse kinematics on a URDF tree (plain Eigen, no Simbody): damped least squares on the pose error of a tool
// frame, from a seed, keeping revolute joints inside their limits.

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <string>

#include "models/urdf_loader.h"

namespace mcv::models {

struct IkOptions {
  int max_iterations = 200;
  double position_tolerance = 1e-9;     // m
  double orientation_tolerance = 1e-9;  // rad
  double damping = 1e-3;                // Levenberg-Marquardt lambda (m, rad scale)
  double limit_margin = 0.05;           // rad: solutions stay this far inside revolute limits
  // The redundant arm's remaining freedom is spent pulling q towards the seed (the home posture) in the null
  // space of the pose task: a gain per iteration in [0, 1) (0: plain damped least squares, whichever solution
  // it lands on; the Gen3 then reaches the door handle with its wrist near the q6 = 0 singularity).
  double posture_gain = 0.5;
};

struct IkResult {
  Eigen::VectorXd q;
  bool converged = false;
  int iterations = 0;
  double position_error = 0.0;     // m
  double orientation_error = 0.0;  // rad
};

// q with link_pose(link, q) * X_link_tool = X_target, from `seed`, the posture nearest the seed in the null space. Throws mcv::InputError for an unknown link or
// a wrong seed size; an unreachable target returns converged = false with the closest q found.
IkResult solve_ik(const RobotDescription& robot, const std::string& link, const Eigen::Isometry3d& X_link_tool,
                  const Eigen::Isometry3d& X_target, const Eigen::VectorXd& seed, const IkOptions& options = {});

}  // namespace mcv::models
