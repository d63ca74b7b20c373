#pragma once
// Pose conventions of ARCHITECTURE.md: poses are [roll, pitch, yaw, x, y, z] with R = Rz(yaw) Ry(pitch) Rx(roll).

#include <Eigen/Dense>

namespace mcv::controllers {

// R = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Matrix3d rotation_from_rpy(double roll, double pitch, double yaw);

// The rotation vector (axis * angle, world frame, angle in [0, pi]) of R_target R_current', i.e. the world-frame
// rotation that takes the current orientation to the target one. Its norm is the angle between the two.
Eigen::Vector3d orientation_error(const Eigen::Matrix3d& R_target, const Eigen::Matrix3d& R_current);

// 6-vector pose error [rotation vector; p_target - p] between two poses [roll, pitch, yaw, x, y, z].
Eigen::Matrix<double, 6, 1> pose_error(const Eigen::Matrix<double, 6, 1>& target,
                                       const Eigen::Matrix<double, 6, 1>& current);

}  // namespace mcv::controllers
