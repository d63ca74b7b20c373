#include "models/spatial.h"

#include <cmath>

namespace mcv::models {

Eigen::Matrix3d rpy_to_rotation(const Eigen::Vector3d& rpy) {
  return (Eigen::AngleAxisd(rpy[2], Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy[1], Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy[0], Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Vector3d rotation_to_rpy(const Eigen::Matrix3d& R) {
  // R = Rz(y) Ry(p) Rx(r): R(2,0) = -sin p, R(2,1) = cos p sin r, R(2,2) = cos p cos r,
  // R(1,0) = sin y cos p, R(0,0) = cos y cos p.
  const double cos_pitch = std::hypot(R(0, 0), R(1, 0));
  const double pitch = std::atan2(-R(2, 0), cos_pitch);
  constexpr double kSingular = 1e-12;
  if (cos_pitch < kSingular) {
    // Gimbal lock: only yaw - roll (pitch = +pi/2) or yaw + roll (pitch = -pi/2) is defined; choose roll = 0.
    return {0.0, pitch, std::atan2(-R(0, 1), R(1, 1))};
  }
  return {std::atan2(R(2, 1), R(2, 2)), pitch, std::atan2(R(1, 0), R(0, 0))};
}

Vector6d pose_from_transform(const Eigen::Isometry3d& X) {
  Vector6d pose;
  pose.head<3>() = rotation_to_rpy(X.linear());
  pose.tail<3>() = X.translation();
  return pose;
}

Eigen::Isometry3d transform_from_pose(const Vector6d& pose) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = rpy_to_rotation(pose.head<3>());
  X.translation() = pose.tail<3>();
  return X;
}

Eigen::Vector3d rotation_log(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

}  // namespace mcv::models
