#include "models/ik.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "models/spatial.h"

namespace mcv::models {
namespace {

// [orientation error (rotation vector of R_target R^T); position error], world frame.
Eigen::Matrix<double, 6, 1> pose_error(const Eigen::Isometry3d& X, const Eigen::Isometry3d& target) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = rotation_log(target.linear() * X.linear().transpose());
  e.tail<3>() = target.translation() - X.translation();
  return e;
}

}  // namespace

IkResult solve_ik(const RobotDescription& robot, const std::string& link, const Eigen::Isometry3d& X_link_tool,
                  const Eigen::Isometry3d& X_target, const Eigen::VectorXd& seed, const IkOptions& options) {
  const int n = static_cast<int>(robot.bodies.size());
  require(seed.size() == n, "solve_ik: expected a seed of " + std::to_string(n) + " joint positions");
  auto tool = [&](const Eigen::VectorXd& q) { return robot.link_pose(link, q) * X_link_tool; };
  auto clamp = [&](Eigen::VectorXd& q) {
    for (int i = 0; i < n; ++i) {
      const TreeBody& b = robot.bodies[i];
      if (std::isfinite(b.lower) && std::isfinite(b.upper) && b.upper - b.lower > 2 * options.limit_margin)
        q[i] = std::clamp(q[i], b.lower + options.limit_margin, b.upper - options.limit_margin);
    }
  };
  IkResult r;
  r.q = seed;
  clamp(r.q);
  constexpr double kStep = 1e-7;  // central differences of the forward kinematics (round-off ~1e-9 relative)
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, n);
  for (r.iterations = 0; r.iterations < options.max_iterations; ++r.iterations) {
    const Eigen::Matrix<double, 6, 1> e = pose_error(tool(r.q), X_target);
    r.orientation_error = e.head<3>().norm();
    r.position_error = e.tail<3>().norm();
    // The first half of the iterations pulls towards the seed's posture as well (the damped null space is not
    // exact, so that phase stalls at ~1e-5); the second refines the pose alone from where it got to.
    const bool posture = r.iterations < options.max_iterations / 2;
    if (!posture && r.position_error < options.position_tolerance &&
        r.orientation_error < options.orientation_tolerance) {
      r.converged = true;
      return r;
    }
    for (int i = 0; i < n; ++i) {
      Eigen::VectorXd qp = r.q, qm = r.q;
      qp[i] += kStep;
      qm[i] -= kStep;
      // The error's change is minus the tool's motion: J here is d(motion)/dq.
      J.col(i) = (pose_error(tool(qm), X_target) - pose_error(tool(qp), X_target)) / (2 * kStep);
    }
    const Eigen::MatrixXd JJt =
        J * J.transpose() + options.damping * options.damping * Eigen::MatrixXd::Identity(6, 6);
    const Eigen::MatrixXd J_pinv = J.transpose() * JJt.ldlt().solve(Eigen::MatrixXd::Identity(6, 6));
    const Eigen::MatrixXd N = Eigen::MatrixXd::Identity(n, n) - J_pinv * J;
    r.q += J_pinv * e;
    if (posture) r.q += options.posture_gain * (N * (seed - r.q));
    clamp(r.q);
  }
  return r;
}

}  // namespace mcv::models
