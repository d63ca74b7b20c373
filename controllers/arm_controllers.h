#pragma once
// Tracking controllers on an arm model: they turn task-level commands into joint torques for the arm.
//
// Every one of them reads the arm's state from the measurements (measured_arm_position / _velocity and, for an
// arm_with_objects model, the object joints from measured_joint_states), evaluates its model plant at that state
// (in a per-worker ArmWorkspace), compensates the model's Coriolis, centrifugal and gravity forces and its
// viscous joint damping (the torques b + D qdot, "compensation" below), and saturates its torques at the URDF effort limits, reporting per joint whether
// it did. Output port "tau" (n_arm). 6-vectors put rotation first (poses [roll, pitch, yaw, x, y, z], twists and
// wrenches [wx, wy, wz, vx, vy, vz] / [tx, ty, tz, fx, fy, fz], world frame, about the end-effector origin).
//
// Sampled-data note (robots-and-scenes.md): the Gen3's joint-7 mass-matrix entry is ~2.7e-4 kg m^2, so a joint-
// space damping d on that joint is stable at control period T with zero-order hold only if d T / I < 2 (d < 0.54
// N m s/rad at 1 kHz). The default gains below are scaled by the model's inertia so that every loop satisfies
// this with a wide margin at 1 kHz.

#include <Eigen/Dense>
#include <memory>
#include <string>
#include <vector>

#include "controllers/controller.h"
#include "controllers/model_templates.h"

namespace mcv::controllers {

using Vector6d = Eigen::Matrix<double, 6, 1>;

// Scratch space of arm controllers: a plant of the controller's model, set to the measured state on each call.
// `terms` holds the plant's M, bias, J, pose, ... at the loaded state (Plant::evaluate_dynamics, one realization),
// q and qdot the loaded state (nq); all are reused between calls, so a tick allocates no model buffers.
class ArmWorkspace final : public ControllerWorkspace {
 public:
  explicit ArmWorkspace(std::unique_ptr<models::Plant> plant) : plant(std::move(plant)) {}
  std::unique_ptr<models::Plant> plant;
  models::DynamicsTerms terms;
  Eigen::VectorXd q, qdot;
};

// Shared machinery of the arm controllers (not a template itself).
class ArmController : public Controller {
 public:
  std::unique_ptr<ControllerWorkspace> make_workspace() const override;
  const ArmModel& model() const { return model_; }
  int n_arm() const { return n_arm_; }
  const Eigen::VectorXd& effort_limits() const { return effort_limits_; }  // n_arm, N m

 protected:
  // Throws mcv::InputError when the model's plant cannot be built.
  explicit ArmController(const ArmModel& model);
  // Sets the workspace plant to the measured state and returns it. Throws mcv::InputError when `ws` is not an
  // ArmWorkspace of this model or the measurements lack the arm state or an object joint of the model.
  models::Plant& load_state(const models::Measurements& y, ControllerWorkspace* ws) const;
  // As load_state, then evaluates the end-effector DynamicsTerms of the workspace plant at that state into the
  // workspace (one realization); returns the workspace. Throws as load_state.
  ArmWorkspace& load_dynamics(const models::Measurements& y, ControllerWorkspace* ws) const;
  // Torques that cancel the model's own dynamics at rest acceleration: Coriolis + centrifugal + gravity (b) plus
  // the model's viscous joint damping (URDF <dynamics damping>), nq entries, at the workspace plant's state.
  Eigen::VectorXd compensation(const models::Plant& plant) const;
  // Output "tau" = clip(tau, -effort, effort) with per-joint saturation flags; state passed through.
  ControllerOutput saturate(const Eigen::VectorXd& tau, const Eigen::VectorXd& state) const;
  // Null-space posture damping on the arm joints (n_arm): N' M_aa (-k qdot_a), N' = I - J_a' Jbar',
  // Jbar = (M^-1)_aa J_a' Lambda: joint damping scaled by the inertia (sampled-data safe for k T < 2 on every
  // joint) that does not accelerate the end effector. M, Minv nq x nq, J 6 x nq, qdot nq.
  Eigen::VectorXd nullspace_damping(const Eigen::MatrixXd& M, const Eigen::MatrixXd& Minv, const Eigen::MatrixXd& J,
                                    const Eigen::MatrixXd& Lambda, const Eigen::VectorXd& qdot, double k) const;
  // The null-space term of a velocity-limit-weighted redundancy resolution (n_arm): with W^-1 = diag(qdot_max^2)
  // and J_W = W^-1 J_a' (J_a W^-1 J_a')^-1, P = I - J_W J_a, and qddot_F = (M^-1 tau_task)_a the joint
  // acceleration the task torques tau_task (nq) produce,
  //   tau_0 = -M_aa P (qddot_F + k qdot_a),   returned as N' tau_0.
  // The arm's joint acceleration becomes J_W (J_a qddot_F) - k P qdot_a: the end effector accelerates exactly as
  // before (N' tau_0 does not move it), but its motion is shared among the joints in proportion to their velocity
  // limits (the weighted least-norm joint rates), and the null-space rate P qdot_a decays at rate k. Requires
  // finite velocity limits (the constructor of a controller that uses it checks).
  Eigen::VectorXd limit_weighted_nullspace(const Eigen::MatrixXd& M, const Eigen::MatrixXd& Minv,
                                           const Eigen::MatrixXd& J, const Eigen::MatrixXd& Lambda,
                                           const Eigen::VectorXd& qdot, const Eigen::VectorXd& tau_task, double k,
                                           double delta) const;
  // Throws mcv::InputError naming the joint when an arm joint's URDF velocity limit is missing or not positive.
  void require_velocity_limits(const std::string& who) const;

  ArmModel model_;
  int n_arm_ = 0;
  int nq_ = 0;
  Eigen::VectorXd effort_limits_;
  Eigen::VectorXd velocity_limits_;          // n_arm, rad/s (URDF; infinite where the URDF gives none)
  std::vector<std::string> object_joints_;   // names of q entries n_arm .. nq-1
  Eigen::MatrixXd reference_mass_matrix_;    // M at the reference configuration (for default gains)
  Eigen::VectorXd joint_damping_;            // nq, the model's viscous joint damping (N m s/rad)
};

// Damped inverse of a symmetric positive semidefinite matrix: with G = V S V', V diag(s_i / (s_i^2 +
// (delta s_max)^2)) V', which equals G^-1 when every s_i >> delta s_max and stays bounded near singularities.
// delta >= 0 (0: the plain inverse on the range of G).
Eigen::MatrixXd damped_inverse(const Eigen::MatrixXd& G, double delta);

// Operational-space inertia Lambda = (J M^-1 J')^-1 with damped_inverse. Sizes: J 6 x n, Minv n x n (SPD).
Eigen::Matrix<double, 6, 6> operational_space_inertia(const Eigen::MatrixXd& J, const Eigen::MatrixXd& Minv,
                                                      double delta);

// PoseForceController(model, force_control_axis_mask): hybrid pose/force control in operational space.
// With G = J M^-1 J' (the end effector's mobility, 6 x 6; Lambda = G^-1), p the pose axes (mask 0) and f the
// force axes (mask 1):
//   a_p = Kp .* e_p + Kd .* (v_d - v)_p        e = pose error [rotation vector; position], v = J qdot
//   F_f = w_f                                   the force axes apply exactly the commanded wrench
//   F_p = G_pp^-1 (a_p - G_pf w_f)              the pose axes accelerate exactly as a_p despite w_f
//   tau = clip(J' F + b(q, qdot) + D_model qdot + N' M (-k_null qdot))
// (with velocity_weighted_redundancy = 1 the last term is ArmController::limit_weighted_nullspace instead),
// so each pose axis behaves as e'' + Kd e' + Kp e = 0 (model-exact) and the force axes meet the inertia
// Lambda_ff = (G / G_pp)^-1, the operational-space inertia with the pose axes held (Lambda_yy for a single force
// axis y). With no force axis, F = Lambda a. b is the model's Coriolis + gravity (gravity and Coriolis
// compensation; the small J-dot qdot term is left to the PD). Inverses are damped (damped_inverse()).
// mask (6, rotation first, world frame): 1 = force-controlled axis, 0 = pose axis. Kp (1/s^2), Kd (1/s) are per
// unit inertia, so the sampled-data condition is Kd T < 2 whatever the arm's inertia.
// Inputs: "target_pose" (6); "target_twist" (6, optional, zero); "wrench" (6, optional, zero; only the masked
// entries are used). Output "tau" (n_arm).
struct PoseForceGains {
  Vector6d pose_stiffness = (Vector6d() << 1600, 1600, 1600, 400, 400, 400).finished();  // 1/s^2
  Vector6d pose_damping = (Vector6d() << 80, 80, 80, 40, 40, 40).finished();             // 1/s (critical)
  double nullspace_damping = 10.0;     // 1/s
  double singularity_damping = 1e-6;   // delta of damped_inverse (relative to the largest mobility)
  // 0: the null space is only damped (the joints move as the dynamically consistent inverse moves them, which
  // favours light joints); 1: limit_weighted_nullspace (the joints share the motion in proportion to their
  // velocity limits).
  double velocity_weighted_redundancy = 0.0;
};

class PoseForceController final : public ArmController {
 public:
  // Throws mcv::InputError when mask has not 6 entries of 0 or 1, or a gain is negative or not finite.
  PoseForceController(const ArmModel& model, const Eigen::VectorXd& force_control_axis_mask,
                      const PoseForceGains& gains = {});

  static const TemplateInfo& template_info();
  const TemplateInfo& info() const override { return template_info(); }
  std::vector<ResolvedPort> input_ports() const override;
  std::vector<ResolvedPort> output_ports() const override;
  ControllerOutput compute(const models::Measurements& y, const PortValues& inputs, const Eigen::VectorXd& state,
                           ControllerWorkspace* workspace) const override;

  // The slowest pose axis's 5 % settling time (each pose axis is a model-exact unit-inertia spring-damper); 0 with
  // no pose axis (the force axes apply the commanded wrench at once); nullopt when a pose axis never settles.
  std::optional<double> error_settling_time() const override;
  const Vector6d& mask() const { return mask_; }
  const PoseForceGains& gains() const { return gains_; }

 private:
  Vector6d mask_;
  std::vector<int> pose_index_, force_index_;  // axes with mask 0 / 1
  PoseForceGains gains_;
};

// CartesianStiffnessController(model): a Cartesian spring-damper at the end effector (impedance without inertia
// shaping):  tau = clip(J' (K .* e + D .* (v_d - v) + w) + b(q, qdot) + D_model qdot
//                       + N' M (k_posture (q_posture - q) - k_null qdot)),
// N' the dynamically consistent null-space projector (the posture term does not move the end effector).
// Physical units: K [N m/rad x3, N/m x3], D [N m s/rad x3, N s/m x3]; k_posture 1/s^2 and k_null 1/s per unit
// inertia. Inputs: "target_pose" (6), "target_twist" (6, optional), "wrench" (6, optional feedforward),
// "nullspace_posture" (n_arm, optional: without it, or with k_posture = 0, the null space is only damped).
// Output "tau" (n_arm).
struct CartesianStiffnessGains {
  // Defaults: rotational 10 N m/rad with 0.07 N m s/rad keeps D T / I ~ 0.26 on the 2.7e-4 kg m^2 wrist.
  Vector6d cartesian_stiffness = (Vector6d() << 10, 10, 10, 500, 500, 500).finished();
  Vector6d cartesian_damping = (Vector6d() << 0.07, 0.07, 0.07, 40, 40, 40).finished();
  double nullspace_damping = 10.0;     // 1/s
  double nullspace_stiffness = 0.0;    // 1/s^2, towards the nullspace_posture input
  double singularity_damping = 1e-6;
};

class CartesianStiffnessController final : public ArmController {
 public:
  // Throws mcv::InputError for negative or non-finite gains.
  explicit CartesianStiffnessController(const ArmModel& model, const CartesianStiffnessGains& gains = {});

  static const TemplateInfo& template_info();
  const TemplateInfo& info() const override { return template_info(); }
  std::vector<ResolvedPort> input_ports() const override;
  std::vector<ResolvedPort> output_ports() const override;
  ControllerOutput compute(const models::Measurements& y, const PortValues& inputs, const Eigen::VectorXd& state,
                           ControllerWorkspace* workspace) const override;
  const CartesianStiffnessGains& gains() const { return gains_; }

 private:
  CartesianStiffnessGains gains_;
};

// JointStiffnessController(model): joint-space spring-damper with Coriolis and gravity compensation:
//   tau = clip(b(q, qdot) + D_model qdot + K .* (q_d - q) + D .* (qdot_d - qdot) + tau_ff)          (arm rows of b)
// K (N m/rad) and D (N m s/rad), n_arm each. Empty vectors select the defaults: K_i = w^2 M_ii, D_i = 2 w M_ii
// with w = 20 rad/s and M_ii the model's mass-matrix diagonal at the reference configuration (critically damped
// about the diagonal inertia; D_i T / M_ii = 0.04 at 1 kHz). Inputs: "q_desired" (n_arm), "qdot_desired" (n_arm,
// optional, zero), "tau_feedforward" (n_arm, optional, zero). Output "tau" (n_arm).
struct JointStiffnessGains {
  Eigen::VectorXd joint_stiffness;  // n_arm, or empty for the default
  Eigen::VectorXd joint_damping;    // n_arm, or empty for the default
};

class JointStiffnessController final : public ArmController {
 public:
  // Throws mcv::InputError for wrong sizes, negative or non-finite gains.
  explicit JointStiffnessController(const ArmModel& model, const JointStiffnessGains& gains = {});

  static const TemplateInfo& template_info();
  const TemplateInfo& info() const override { return template_info(); }
  std::vector<ResolvedPort> input_ports() const override;
  std::vector<ResolvedPort> output_ports() const override;
  ControllerOutput compute(const models::Measurements& y, const PortValues& inputs, const Eigen::VectorXd& state,
                           ControllerWorkspace* workspace) const override;
  const Eigen::VectorXd& stiffness() const { return stiffness_; }
  const Eigen::VectorXd& damping() const { return damping_; }
  // The torques its law adds to cancel the model's dynamics (compensation()) at `plant`'s state (nq).
  Eigen::VectorXd compensation_of(const models::Plant& plant) const { return compensation(plant); }

 private:
  Eigen::VectorXd stiffness_, damping_;
};

// IdentityController(model): passes joint torques through, saturated at the effort limits.
// Input "tau" (n_arm); output "tau" (n_arm). No compensation of any kind. Needs no workspace.
class IdentityController final : public ArmController {
 public:
  explicit IdentityController(const ArmModel& model);

  static const TemplateInfo& template_info();
  const TemplateInfo& info() const override { return template_info(); }
  std::vector<ResolvedPort> input_ports() const override;
  std::vector<ResolvedPort> output_ports() const override;
  std::unique_ptr<ControllerWorkspace> make_workspace() const override { return nullptr; }
  ControllerOutput compute(const models::Measurements& y, const PortValues& inputs, const Eigen::VectorXd& state,
                           ControllerWorkspace* workspace) const override;
};

}  // namespace mcv::controllers
