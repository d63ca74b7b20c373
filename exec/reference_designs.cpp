#include "exec/reference_designs.h"

#include <cmath>

#include "controllers/arm_controllers.h"
#include "controllers/path_controllers.h"
#include "core/error.h"
#include "models/ik.h"
#include "models/spatial.h"
#include "models/urdf_loader.h"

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

namespace {

// Joint configurations along the handle's arc about the planned hinge, chained from the start; each seed has the
// wrist's Actuator6 pulled halfway to 0 (its limit is where the gripper turning with the handle drives it), and a
// point the inverse kinematics cannot reach repeats the last one reached.
std::vector<Eigen::VectorXd> planned_joint_path(const TaskSpec& task, const models::DoorSpec& door,
                                                const DoorBaselineOptions& o) {
  models::DoorSpec planned = door;
  planned.radius = planned.radius_lower = planned.radius_upper = o.planned_radius;
  const models::Plant plant(task.plant_spec());
  const models::RobotDescription robot = models::load_urdf(models::urdf_path(task.robot));
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  tool.translation() = Eigen::Vector3d(0.0, 0.0, door.grasp_offset);
  std::vector<Eigen::VectorXd> path = {plant.start_arm_configuration()};
  for (int k = 1; k <= o.steps; ++k) {
    Eigen::VectorXd seed = path.back();
    if (seed.size() > 5) seed[5] *= 0.5;
    const models::IkResult ik = models::solve_ik(robot, plant.ee_frame_name(), tool,
                                                 planned.handle_pose(o.arc_deg * M_PI / 180.0 * k / o.steps), seed);
    path.push_back(ik.converged ? ik.q : path.back());
  }
  return path;
}

// The minimum-jerk joint path along the planned points: q_desired and qdot_desired at the measured time.
TrackingConverter joint_path_converter(std::vector<Eigen::VectorXd> path, double duration, double start_time) {
  controllers::CartesianPath timing;  // only its progress is used: s(t), ds/dt
  timing.center = Eigen::Vector3d::Zero();
  timing.duration = duration;
  timing.start_time = start_time;
  const controllers::CartesianInterpolationController clock(timing);
  const int steps = static_cast<int>(path.size()) - 1;
  return [path = std::move(path), clock, steps](const models::Measurements& y, const PortValues&) {
    double s = 0.0, s_dot = 0.0;
    clock.progress(y.time, s, s_dot);
    const double u = s * steps;
    const int i = std::min(static_cast<int>(u), steps - 1);
    const Eigen::VectorXd dq = path[i + 1] - path[i];
    PortValues p;
    p["q_desired"] = path[i] + (u - i) * dq;
    p["qdot_desired"] = dq * (s_dot * steps);
    return p;
  };
}

}  // namespace

ControlSystem make_door_position_baseline(const TaskSpec& task, const DoorBaselineOptions& o) {
  const models::DoorSpec* door = task.scene.find<models::DoorSpec>();
  require(door != nullptr && door->grasped, task.source + ": the door baseline needs a grasped scene.door");
  require(o.planned_radius > 0.0 && o.steps >= 1 && o.open_time > 0.0 && o.bandwidth > 0.0,
          "make_door_position_baseline: planned_radius, steps, open_time and bandwidth must be positive");
  const std::vector<Eigen::VectorXd> path = planned_joint_path(task, *door, o);
  TrackingConverter converter = joint_path_converter(path, o.open_time, o.start_time);
  const controllers::ArmModel model = controllers::setup_arm_model(models::to_string(task.robot));
  const std::unique_ptr<models::Plant> arm = model.make_plant();
  arm->set_q(path.front());
  const Eigen::VectorXd m = arm->mass_matrix().diagonal();
  const controllers::JointStiffnessGains gains{o.bandwidth * o.bandwidth * m, 2.0 * o.bandwidth * m};
  return ControlSystem(nullptr, TaskConverter(), std::make_unique<controllers::JointStiffnessController>(model, gains),
                       std::move(converter));
}



ControlSystem make_wipe_position_baseline(const TaskSpec& task, const WipeBaselineOptions& o) {
  const models::WipeSpec* w = task.scene.find<models::WipeSpec>();
  require(w != nullptr, task.source + ": the wipe baseline needs a scene.wipe");
  require(o.steps >= 1 && o.duration > 0.0 && o.bandwidth > 0.0 && o.desired_force >= 0.0,
          "make_wipe_position_baseline: steps, duration and bandwidth must be positive, desired_force >= 0");
  const double height = std::isnan(o.planned_height) ? w->board_height : o.planned_height;
  const double depth = o.desired_force / w->contact.stiffness;
  const models::Plant plant(task.plant_spec());
  const models::RobotDescription robot = models::load_urdf(models::urdf_path(task.robot));
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  tool.translation() = Eigen::Vector3d(0.0, 0.0, w->eraser_offset);
  std::vector<Eigen::VectorXd> path;
  Eigen::VectorXd seed = plant.start_arm_configuration();
  for (int k = 0; k <= o.steps; ++k) {
    Eigen::Isometry3d target = w->start_pose();
    const double y = w->marks_y_start + (w->marks_y_end - w->marks_y_start) * k / o.steps;
    target.translation() = Eigen::Vector3d(w->marks_x, y, height - depth);
    const models::IkResult ik = models::solve_ik(robot, plant.ee_frame_name(), tool, target, seed);
    require(ik.converged, "make_wipe_position_baseline: the strip point y = " + std::to_string(y) +
                              " m is out of the arm's reach");
    path.push_back(ik.q);
    seed = ik.q;
  }
  const controllers::ArmModel model = controllers::setup_arm_model(models::to_string(task.robot));
  const std::unique_ptr<models::Plant> arm = model.make_plant();
  arm->set_q(path.front());
  const Eigen::VectorXd m = arm->mass_matrix().diagonal();
  const controllers::JointStiffnessGains gains{o.bandwidth * o.bandwidth * m, 2.0 * o.bandwidth * m};
  return ControlSystem(nullptr, TaskConverter(), std::make_unique<controllers::JointStiffnessController>(model, gains),
                       joint_path_converter(std::move(path), o.duration, o.start_time));
}

}  // namespace mcv::exec
