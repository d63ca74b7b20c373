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
};

struct IkResult {
  Eigen::VectorXd q;
  bool converged = false;
  int iterations = 0;
  double position_error = 0.0;     // m
  double orientation_error = 0.0;  // rad
};

// q with link_pose(link, q) * X_link_tool = X_target, from `seed`. Throws mcv::InputError for an unknown link or
// a wrong seed size; an unreachable target returns converged = false with the closest q found.
IkResult solve_ik(const RobotDescription& robot, const std::string& link, const Eigen::Isometry3d& X_link_tool,
                  const Eigen::Isometry3d& X_target, const Eigen::VectorXd& seed, const IkOptions& options = {});

}  // namespace mcv::models
