#include "exec/reference_designs.h"

#include <cmath>

#include "controllers/arm_controllers.h"
#include "core/error.h"

namespace mcv::exec {
namespace {
constexpr double kGravity = 9.81;  // m/s^2, as the plant (PlantOptions::gravity)
}

AxisInertia arm_inertia_along(const models::Plant& arm, const Eigen::Vector3d& axis) {
  require(std::abs(axis.norm() - 1.0) < 1e-9, "arm_inertia_along: axis must be a unit vector");
  const Eigen::MatrixXd J = arm.ee_jacobian();
  const Eigen::MatrixXd Minv = arm.mass_matrix().llt().solve(Eigen::MatrixXd::Identity(arm.nq(), arm.nq()));
  Eigen::Matrix<double, 6, 1> e;
  e << 0, 0, 0, axis;
  const Eigen::Matrix<double, 6, 6> G = J * Minv * J.transpose();
  return {e.dot(G.ldlt().solve(e)), 1.0 / e.dot(G * e)};
}

controllers::LinearModel balance_linear_model(double effective_cart_mass, const models::CartPoleSpec& cp) {
  require(std::isfinite(effective_cart_mass) && effective_cart_mass > 0.0,
          "balance_linear_model: effective_cart_mass must be a positive mass in kg");
  require(cp.pole_mass > 0.0 && cp.pole_length > 0.0,
          "balance_linear_model: pole_mass and pole_length must be positive");
  require(!cp.uniform_pole, "balance_linear_model: only the point-mass pole is modelled");
  const double M = effective_cart_mass, m = cp.pole_mass, l = cp.pole_length;
  Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
  A(0, 2) = 1.0;
  A(1, 3) = 1.0;
  A(2, 1) = m * kGravity / M;
  A(3, 1) = (M + m) * kGravity / (M * l);
  Eigen::Vector4d B(0.0, 0.0, 1.0 / M, 1.0 / (M * l));
  return controllers::setup_linear_model(Eigen::Vector4d::Zero(), Eigen::VectorXd::Zero(1), A, B);
}

BalanceDesign make_balance_design(const TaskSpec& task, const BalanceDesignOptions& options) {
  const models::CartPoleSpec* cart_pole = task.scene.find<models::CartPoleSpec>();
  require(cart_pole != nullptr, task.source + ": the balance design needs a scene.cart_pole");
  const models::CartPoleSpec& cp = *cart_pole;
  const std::string arm_name = models::to_string(task.robot);
  const controllers::ArmModel arm_model = controllers::setup_arm_model(arm_name);
  const controllers::ArmModel tracking_model = options.tracking_model_with_objects
                                                   ? controllers::setup_arm_with_objects_model(arm_name, task.scene)
                                                   : arm_model;

  // The start pose of the end effector: the task's arm configuration on the arm model (the cart-pole does not
  // move the end-effector frame).
  std::unique_ptr<models::Plant> arm = arm_model.make_plant();
  arm->set_q(task.arm_at_home ? models::home_configuration(task.robot) : task.initial_arm);
  arm->set_qdot(Eigen::VectorXd::Zero(arm->nq()));
  const models::Vector6d start_pose = arm->ee_pose();

  const AxisInertia arm_inertia_y = arm_inertia_along(*arm, Eigen::Vector3d::UnitY());
  double effective_cart_mass = cp.cart_mass;
  if (options.cart_mass_model == CartMassModel::kWithArmInertia) effective_cart_mass += arm_inertia_y.held;
  if (options.cart_mass_model == CartMassModel::kWithFreeArmInertia) effective_cart_mass += arm_inertia_y.free;
  controllers::LinearModel task_model = balance_linear_model(effective_cart_mass, cp);

  auto lqr = std::make_unique<controllers::LqrController>(
      task_model, Eigen::Matrix4d(options.Q_diagonal.asDiagonal()), Eigen::MatrixXd::Constant(1, 1, options.R));
  Eigen::MatrixXd K = lqr->K();
  const double y0 = start_pose[4];
  const std::string pole = task.balance.pole_joint;
  TaskConverter task_converter = [y0, pole](const models::Measurements& y) {
    const auto& pin = y.joint_states.at(pole);
    PortValues p;
    p["x"] = Eigen::Vector4d(y.ee_pose[4] - y0, pin.positions[0], y.ee_twist[4], pin.velocities[0]);
    return p;
  };
  TrackingConverter tracking_converter = [start_pose](const models::Measurements&, const PortValues& task) {
    PortValues p;
    p["target_pose"] = start_pose;
    models::Vector6d wrench = models::Vector6d::Zero();
    wrench[4] = task.at("task_u")[0];
    p["wrench"] = wrench;
    return p;
  };
  Eigen::VectorXd mask = Eigen::VectorXd::Zero(6);
  mask[4] = 1.0;
  return BalanceDesign{ControlSystem(std::move(lqr), std::move(task_converter),
                                    std::make_unique<controllers::PoseForceController>(tracking_model, mask,
                                                                                 options.tracking_gains),
                                    std::move(tracking_converter)),
                      effective_cart_mass, arm_inertia_y, std::move(task_model), std::move(K)};
}

}  // namespace mcv::exec
