#pragma once
// Reference computations for the plant tests, written in plain Eigen on the URDF description and deliberately
// independent of Simbody: forward kinematics by chained transforms, Jacobians by central differences, the mass
// matrix from body Jacobians (M = sum m Jv^T Jv + Jw^T I_world Jw) and gravity torques from moments of weights.

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <string>

#include "core/error.h"
#include "core/rng.h"
#include "models/spatial.h"
#include "models/urdf_loader.h"

namespace mcv::models::testing {

// Central-difference step for kinematic quantities of O(1) m and rad. Truncation error ~ h^2 = 1e-10 (third
// derivatives of FK are O(1) for an arm of ~1 m), round-off ~ eps / h = 2e-11: 1e-8 covers both with margin.
constexpr double kFdStep = 1e-5;
constexpr double kFdTolerance = 1e-8;

// Uniform random joint positions inside the limits (continuous joints in [-pi, pi]).
inline Eigen::VectorXd random_configuration(const RobotDescription& robot, Rng& rng) {
  Eigen::VectorXd q(robot.bodies.size());
  for (size_t i = 0; i < robot.bodies.size(); ++i) {
    const TreeBody& b = robot.bodies[i];
    const double lo = std::isfinite(b.lower) ? b.lower : -M_PI;
    const double hi = std::isfinite(b.upper) ? b.upper : M_PI;
    q[i] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return q;
}

// 6 x n Jacobian of a point fixed in a body (given in the body frame) by central differences of the FK:
// angular rows from the rotation log of R(q + h e_i) R(q - h e_i)^T, linear rows from the point positions.
inline Eigen::MatrixXd fd_point_jacobian(const RobotDescription& robot, const std::string& link,
                                         const Eigen::Vector3d& point, const Eigen::VectorXd& q) {
  const int n = static_cast<int>(q.size());
  Eigen::MatrixXd J(6, n);
  for (int i = 0; i < n; ++i) {
    Eigen::VectorXd qp = q, qm = q;
    qp[i] += kFdStep;
    qm[i] -= kFdStep;
    const Eigen::Isometry3d Xp = robot.link_pose(link, qp), Xm = robot.link_pose(link, qm);
    J.block<3, 1>(0, i) = rotation_log(Xp.linear() * Xm.linear().transpose()) / (2 * kFdStep);
    J.block<3, 1>(3, i) = (Xp * point - Xm * point) / (2 * kFdStep);
  }
  return J;
}

// M(q) of the arm from the description: every body's COM Jacobian and world inertia.
inline Eigen::MatrixXd reference_mass_matrix(const RobotDescription& robot, const Eigen::VectorXd& q) {
  const int n = static_cast<int>(q.size());
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n, n);
  for (const TreeBody& b : robot.bodies) {
    const Eigen::MatrixXd J = fd_point_jacobian(robot, b.link, b.com, q);
    const Eigen::Matrix3d R = robot.link_pose(b.link, q).linear();
    const Eigen::Matrix3d I_world = R * b.inertia_com * R.transpose();
    M += b.mass * J.bottomRows<3>().transpose() * J.bottomRows<3>() +
         J.topRows<3>().transpose() * I_world * J.topRows<3>();
  }
  return M;
}

// Joint torques that hold q against gravity g (m/s^2 along -z): tau_i = - sum_b m_b g . dp_com_b/dq_i.
inline Eigen::VectorXd reference_gravity_torques(const RobotDescription& robot, const Eigen::VectorXd& q,
                                                 double g) {
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(q.size());
  for (const TreeBody& b : robot.bodies) {
    const Eigen::MatrixXd J = fd_point_jacobian(robot, b.link, b.com, q);
    tau += b.mass * g * J.row(5).transpose();  // d(m g z)/dq: the potential energy gradient
  }
  return tau;
}

// Expects `fn` to throw mcv::InputError whose message contains every fragment.
template <typename Fn>
void expect_input_error(Fn fn, std::initializer_list<std::string> fragments) {
  try {
    fn();
    ADD_FAILURE() << "expected mcv::InputError";
  } catch (const InputError& e) {
    for (const std::string& f : fragments) {
      EXPECT_NE(std::string(e.what()).find(f), std::string::npos) << "message: " << e.what() << "\nmissing: " << f;
    }
  }
}

}  // namespace mcv::models::testing
