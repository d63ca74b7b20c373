#include "controllers/pose_math.h"

namespace mcv::controllers {

Eigen::Matrix3d rotation_from_rpy(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Vector3d orientation_error(const Eigen::Matrix3d& R_target, const Eigen::Matrix3d& R_current) {
  // Eigen's AngleAxis conversion goes through a quaternion, which stays accurate near 0 and near pi.
  const Eigen::AngleAxisd aa(R_target * R_current.transpose());
  return aa.axis() * aa.angle();
}

Eigen::Matrix<double, 6, 1> pose_error(const Eigen::Matrix<double, 6, 1>& target,
                                       const Eigen::Matrix<double, 6, 1>& current) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = orientation_error(rotation_from_rpy(target[0], target[1], target[2]),
                                  rotation_from_rpy(current[0], current[1], current[2]));
  e.tail<3>() = target.tail<3>() - current.tail<3>();
  return e;
}

}  // namespace mcv::controllers
