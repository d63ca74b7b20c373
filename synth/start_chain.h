#pragma once
// The arm's serial chain as a dialogue's opening shows it (internal to the builtin designer): each joint's axis
// and a point on it, and the end effector's frame, all in the world frame at the start configuration q0.

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace mcv::synth {

// A serial chain as the start pose shows it: each joint's axis and a point on it, and the end effector's frame
// (all in the world frame at the start). Its forward kinematics is the product of exponentials: joint i turns
// everything after it about its axis, moved by the joints before it.
struct StartChain {
  std::vector<Eigen::Vector3d> axis, point;
  std::vector<std::string> names;  // joint names in chain order
  Eigen::VectorXd q0;              // the start configuration the frames are at
  Eigen::Matrix3d R_ee;
  Eigen::Vector3d p_ee;

  // The end effector's frame and the geometric Jacobian (rotation first) at the start configuration + dq.
  void kinematics(const Eigen::VectorXd& dq, Eigen::Matrix3d& R, Eigen::Vector3d& p, Eigen::MatrixXd& J) const {
    const std::size_t n = axis.size();
    Eigen::Matrix3d Rc = Eigen::Matrix3d::Identity();  // the motion of the joints before i
    Eigen::Vector3d tc = Eigen::Vector3d::Zero();
    std::vector<Eigen::Vector3d> z(n), o(n);
    for (std::size_t i = 0; i < n; ++i) {
      z[i] = Rc * axis[i];
      o[i] = Rc * point[i] + tc;
      const Eigen::Matrix3d Ri = Eigen::AngleAxisd(dq[static_cast<Eigen::Index>(i)], z[i]).toRotationMatrix();
      tc = o[i] + Ri * (tc - o[i]);
      Rc = Ri * Rc;
    }
    R = Rc * R_ee;
    p = Rc * p_ee + tc;
    J.resize(6, static_cast<Eigen::Index>(n));
    for (std::size_t i = 0; i < n; ++i) J.col(static_cast<Eigen::Index>(i)) << z[i], z[i].cross(p - o[i]);
  }

  // The least-norm joint motion that puts the end effector at its start pose moved by s along world y
  // (Newton steps with the pseudo-inverse, from the start configuration). With `metric` (one positive entry per
  // joint, W^-1 = diag(metric)), the W-weighted pseudo-inverse W^-1 J' (J W^-1 J')^-1: joints with larger entries
  // move more.
  Eigen::VectorXd along_y(double s, const Eigen::VectorXd& metric = Eigen::VectorXd()) const {
    const Eigen::Index n = static_cast<Eigen::Index>(axis.size());
    const Eigen::VectorXd w = metric.size() == n ? metric : Eigen::VectorXd::Ones(n);
    Eigen::VectorXd dq = Eigen::VectorXd::Zero(n);
    for (int it = 0; it < 50; ++it) {
      Eigen::Matrix3d R;
      Eigen::Vector3d p;
      Eigen::MatrixXd J;
      kinematics(dq, R, p, J);
      const Eigen::AngleAxisd rot(R_ee * R.transpose());
      Eigen::VectorXd err(6);
      err << rot.angle() * rot.axis(), p_ee + Eigen::Vector3d(0, s, 0) - p;
      if (err.norm() < 1e-12) break;
      const Eigen::MatrixXd WJt = w.asDiagonal() * J.transpose();
      dq += WJt * (J * WJt).ldlt().solve(err);
    }
    return dq;
  }
};

}  // namespace mcv::synth
