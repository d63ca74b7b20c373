#pragma once
// Hand-written reference designs: what a competent control engineer would build from the templates for a task.
// They are the baseline the synthesized designs are compared with, and the fixtures of the executor's tests and
// benchmarks.

#include <Eigen/Dense>

#include "controllers/arm_controllers.h"
#include "controllers/linear_controllers.h"
#include "controllers/model_templates.h"
#include "exec/control_system.h"
#include "exec/task_spec.h"

namespace mcv::exec {

// Which cart mass the balance task model counts.
enum class CartMassModel {
  kCartOnly,        // the cart's own mass (0.1 kg): ignores the arm the cart is welded to
  kWithArmInertia,      // cart mass + arm_inertia_along(start pose, world y).held = Lambda_yy of the arm
  kWithFreeArmInertia,  // cart mass + arm_inertia_along(start pose, world y).free
};

// The arm's operational-space inertia along the unit world direction `axis` (3) at the current state of `arm`
// (an arm-only plant), in kg:
//   held = e' Lambda e with Lambda = (J M^-1 J')^-1, e = [0; axis]: the inertia a force along the axis meets
//          when the other five axes are held, which is what the force axis of PoseForceController feels;
//   free = 1 / (e' J M^-1 J' e): the inertia when the other axes are free (always <= held).
struct AxisInertia {
  double held = 0.0;
  double free = 0.0;
};
AxisInertia arm_inertia_along(const models::Plant& arm, const Eigen::Vector3d& axis);

// Linearized cart-pole about the upright pole, task state [y, theta, y', theta'] (cart position along world y
// relative to its start, PolePin angle with positive = tip towards -y, rates), task control the force on the
// cart along world +y. With M the effective cart mass, m the pole's tip mass and l its length (point mass):
//   y''     = (F + m g theta) / M
//   theta'' = ((M + m) g theta + F) / (M l)
// Throws mcv::InputError for non-positive masses or length, or a uniform pole (not modelled here).
controllers::LinearModel balance_linear_model(double effective_cart_mass, const models::CartPoleSpec& cart_pole);

struct BalanceDesignOptions {
  CartMassModel cart_mass_model = CartMassModel::kWithArmInertia;
  Eigen::Vector4d Q_diagonal = Eigen::Vector4d(2000.0, 100.0, 10.0, 1.0);  // weights of [y, theta, y', theta']
  double R = 1.0;                                                         // weight of the force (N^-2)
  // The tracking controller's model: the arm with the cart-pole (gravity of the cart and pole compensated, the
  // cart's mass in Lambda) or the arm alone (the payload is a disturbance the pose axes reject).
  bool tracking_model_with_objects = true;
  controllers::PoseForceGains tracking_gains;
};

struct BalanceDesign {
  ControlSystem system;
  double effective_cart_mass = 0.0;  // kg, the M of the task model
  AxisInertia arm_inertia_y;         // kg, arm_inertia_along(start pose, world y)
  controllers::LinearModel task_model;
  Eigen::MatrixXd K;                 // 1 x 4 LQR gain
};

// The balance design: LQRController on balance_linear_model (task state from measured_ee_pose / _twist and
// PolePin; y relative to the start pose) feeding the force along world y of a PoseForceController on the arm
// model with mask [0, 0, 0, 0, 1, 0] that holds the other five axes at the task's start pose.
// `task` must have a cart-pole scene. Throws mcv::InputError otherwise.
BalanceDesign make_balance_design(const TaskSpec& task, const BalanceDesignOptions& options = {});

// The position-controlled door baseline of issue 11 (the original study's comparison): stiff joint-space tracking
// (JointStiffnessController, K = w^2 M_ii and D = 2 w M_ii at the start configuration) of a joint path planned
// by inverse kinematics along the handle's arc about a hinge at planned_radius (the true radius is the scene's),
// the path timed by the minimum-jerk profile of CartesianInterpolationController. With the radius wrong, the arm
// fights the door's constraint: large grasp forces and joint torques, which the compliant design avoids.
struct DoorBaselineOptions {
  double planned_radius = 0.4;  // m
  double arc_deg = 90.0;        // the planned opening
  double open_time = 5.0;       // s
  double start_time = 0.2;      // s
  double bandwidth = 50.0;      // rad/s, the joint PD's w (D T / M_ii = 0.1 at 1 kHz: sampled-data safe)
  int steps = 40;               // inverse-kinematics points along the arc
};
// `task` must have a grasped door scene. Throws mcv::InputError otherwise.
ControlSystem make_door_position_baseline(const TaskSpec& task, const DoorBaselineOptions& options = {});

// The position-controlled wiping baseline of issue 11: stiff joint-space tracking (JointStiffnessController,
// K = w^2 M_ii, D = 2 w M_ii at the start configuration) of a joint path planned by inverse kinematics for the
// eraser's tip sliding along the strip at the depth desired_force / contact_stiffness below planned_height (the
// board's nominal top; NaN: the scene's), timed by the minimum-jerk profile. When the true board is off its
// nominal height the plan presses it too hard or misses it: force control is what the task needs.
struct WipeBaselineOptions {
  double planned_height = NAN;  // m, the nominal board top the path is planned for (NaN: the scene's)
  double desired_force = 5.0;   // N
  double duration = 4.0;        // s, the sweep
  double start_time = 0.5;      // s
  double bandwidth = 50.0;      // rad/s (D T / M_ii = 0.1 at 1 kHz: sampled-data safe)
  int steps = 40;               // inverse-kinematics points along the strip
};
// `task` must have a wipe scene. Throws mcv::InputError otherwise.
ControlSystem make_wipe_position_baseline(const TaskSpec& task, const WipeBaselineOptions& options = {});

}  // namespace mcv::exec
