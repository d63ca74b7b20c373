#pragma once
// Rotation and pose conventions shared by the models (plain Eigen, no Simbody).
//
// Poses are [roll, pitch, yaw, x, y, z] with R = Rz(yaw) Ry(pitch) Rx(roll), the URDF rpy convention (fixed-axis
// X, then Y, then Z). Angles are in rad, positions in m.

#include <Eigen/Dense>
#include <Eigen/Geometry>

namespace mcv::models {

using Vector6d = Eigen::Matrix<double, 6, 1>;

// R = Rz(rpy[2]) Ry(rpy[1]) Rx(rpy[0]).
Eigen::Matrix3d rpy_to_rotation(const Eigen::Vector3d& rpy);

// The inverse of rpy_to_rotation for a rotation matrix R: roll, yaw in (-pi, pi], pitch in [-pi/2, pi/2].
// At the singularity |pitch| = pi/2 (cos(pitch) below 1e-12) roll is set to 0 and yaw carries the whole
// rotation about the vertical, so the result still reproduces R.
Eigen::Vector3d rotation_to_rpy(const Eigen::Matrix3d& R);

// [roll, pitch, yaw, x, y, z] of a rigid transform, and back.
Vector6d pose_from_transform(const Eigen::Isometry3d& X);
Eigen::Isometry3d transform_from_pose(const Vector6d& pose);

// The rotation vector (axis times angle, angle in [0, pi]) of R: exp([w]x) = R.
Eigen::Vector3d rotation_log(const Eigen::Matrix3d& R);

}  // namespace mcv::models
