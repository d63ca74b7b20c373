#pragma once
// The Plant: a robot arm and its scene objects simulated by Simbody, behind a plain C++ facade.
// No Simbody type appears here (PITFALLS.md): the implementation lives in models/plant.cpp (-UNDEBUG, C++17).
//
// Conventions (ARCHITECTURE.md): generalized coordinates are the arm joints Actuator1..N in URDF order, then
// the objects' joints (e.g. PolePin) in scene order; all are 1-DoF here, so nq == nv. 6-vectors put rotation
// first: poses [roll, pitch, yaw, x, y, z] with R = Rz(yaw) Ry(pitch) Rx(roll) (URDF rpy), twists and wrenches
// [wx, wy, wz, vx, vy, vz] in the world frame. Jacobians are 6 x nq, angular rows first, world frame, of the
// frame origin named.
//
// Threads: a Plant owns its Simbody system and state and is not thread safe; use clone() for one plant per
// worker (the clone has its own system built from the same immutable PlantSpec, and the same state).

#include <Eigen/Dense>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "models/scene.h"

namespace mcv::models {

using Vector6d = Eigen::Matrix<double, 6, 1>;

enum class ArmType { kKinovaGen3, kFrankaPanda };
// "kinova_gen3" | "franka_panda"; arm_type_from_name throws mcv::InputError listing the valid names.
ArmType arm_type_from_name(const std::string& name);
const char* to_string(ArmType arm);
// Path of the robot's URDF (models/robots/<name>.urdf under the source tree, or MCVERIFY_DATA_DIR).
std::string urdf_path(ArmType arm);
// The reference configuration: Gen3 "home" and Panda "ready" of ../shared/data/robots-and-scenes.md.
Eigen::VectorXd home_configuration(ArmType arm);

struct JointInfo {
  std::string name;
  std::string type;         // "revolute" | "continuous" | "prismatic"
  int index = 0;            // position in q
  bool actuated = true;     // arm joints are; object joints (PolePin, DoorHinge) are not
  double lower = -INFINITY, upper = INFINITY;  // position limits (rad or m); infinite for continuous
  double velocity_limit = INFINITY;
  double effort_limit = INFINITY;
  double damping = 0.0;     // viscous, N m s/rad
};

struct PlantOptions {
  bool gravity = true;              // -9.81 m/s^2 along world z
  bool joint_damping = true;        // apply URDF joint damping
  bool weld_end_effector = false;   // weld the end-effector frame to ground at the initial pose (force tests)
  double integrator_accuracy = 1e-8;  // Simbody RungeKuttaMerson accuracy between control ticks
  // The error-controlled Simbody integrator advance() uses. RungeKuttaMerson (4th order, 5 realizations per
  // step) is the reference; RungeKutta3 (3rd order, 3 per step) costs ~40% less per 1 ms tick at the same
  // accuracy setting (benchmarks/RESULTS.md, "Plant").
  // The further Simbody integrators, for the accuracy/cost trade-off of benchmarks/RESULTS.md ("Executor"):
  // RungeKuttaFeldberg (5th order, 6 realizations per step), SemiExplicitEuler2 (1st/2nd order embedded pair,
  // 2 per step), Verlet (2nd order, ~2 per step).
  // Two further methods are ours (models/plant.cpp), not Simbody's integrators: explicit Runge-Kutta at a fixed
  // step straight on the Simbody state, without Simbody's integrator bookkeeping (error norm, projection, event
  // checks: ~0.1 M instructions per 1 ms tick, benchmarks/RESULTS.md "Executor"). They need fixed_step > 0 and a
  // plant without constraints (not weld_end_effector); otherwise the Plant constructor throws mcv::InputError.
  // kExplicitHeun: the explicit trapezoidal rule (2nd order, 2 realizations per step); kExplicitKutta3: Kutta's
  // third-order rule (3 realizations per step; the rule of Simbody's RungeKutta3, same trajectory to round-off).
  // integrator_accuracy and max_step do not apply to them. On the 10 s balance run at fixed_step = 1 ms, Heun
  // stays within 8e-6 rad (pole), 1.6e-5 rad (arm), 3.5e-6 m (end effector) of RungeKuttaMerson at 1e-8; the
  // executor's tasks use it (TaskSpec::plant_spec()).
  enum class Integrator {
    kRungeKuttaMerson,
    kRungeKutta3,
    kRungeKuttaFeldberg,
    kSemiExplicitEuler2,
    kVerlet,
    kExplicitHeun,
    kExplicitKutta3
  };
  Integrator integrator = Integrator::kRungeKuttaMerson;
  // > 0: every integrator step is exactly this long (s) and no step is rejected (Simbody's setFixedStepSize:
  // initial = minimum = maximum step; our explicit rules step so by construction), i.e. error control off; a
  // step is shortened only to end exactly at a tick. 0 (default): error-controlled steps at integrator_accuracy.
  // Must be finite and >= 0.
  // Measured on the 10 s balance run (benchmarks/RESULTS.md, "Executor"): kRungeKutta3 with fixed_step = 1e-3
  // (3 realizations per tick, Merson takes 1 step of 5) stays within 1.0e-7 rad (pole) and 2e-7 rad (arm) of
  // RungeKuttaMerson at 1e-8, for 30 % less CPU; kSemiExplicitEuler2 at 1e-3 is off by 1.8e-4 rad.
  double fixed_step = 0.0;
  // > 0: upper bound on the error-controlled step (s), e.g. the control period so that a tick is never crossed
  // by a step that then has to be cut. 0 (default): no bound. Ignored when fixed_step > 0.
  double max_step = 0.0;
};

// Counters of the plant's integrator since construction (Simbody's own, summed over restarts of the integrator
// by set_q/set_qdot/set_time): accepted steps, attempted steps (accepted + rejected) and realizations (calls of
// the system's equations of motion). Their ratios are what advance() costs per tick.
struct IntegratorStatistics {
  long steps_taken = 0;
  long steps_attempted = 0;
  long realizations = 0;
};

// The operational-space quantities of one frame and the whole-body dynamics, evaluated together at one state
// (Plant::evaluate_dynamics): one realization through Stage::Velocity serves all of them.
//   M (nq x nq) the mass matrix, bias (nq) Coriolis + centrifugal + gravity (as bias_forces()), gravity (nq, as
//   gravity_forces()), J (6 x nq) the frame's Jacobian (as ee_jacobian() / body_jacobian()), pose and twist of
//   the frame (as ee_pose() / ee_twist()), jdot_qdot (6) = Jdot qdot, the frame's bias acceleration [angular;
//   linear of the origin] in the world frame (the spatial acceleration at zero qddot).
// The buffers are resized on the first call only; reuse one DynamicsTerms per worker to avoid allocation.
struct DynamicsTerms {
  Eigen::MatrixXd M;
  Eigen::VectorXd bias, gravity;
  Eigen::MatrixXd J;
  Vector6d pose = Vector6d::Zero();
  Vector6d twist = Vector6d::Zero();
  Vector6d jdot_qdot = Vector6d::Zero();
};

// Everything a designer may read, by the names of ARCHITECTURE.md.
struct Measurements {
  double time = 0.0;
  Eigen::VectorXd arm_position, arm_velocity;  // measured_arm_position / _velocity (n_arm)
  Vector6d ee_pose = Vector6d::Zero();         // measured_ee_pose
  Vector6d ee_twist = Vector6d::Zero();        // measured_ee_twist
  Vector6d ee_wrench = Vector6d::Zero();       // measured_ee_wrench: wrench the environment applies at the EE
                                               // (the weld's, plus end-effector wrench sensors: the grasp)
  struct JointState { Eigen::VectorXd positions, velocities; };
  std::map<std::string, JointState> joint_states;  // measured_joint_states, every joint incl. PolePin
  std::map<std::string, Vector6d> body_poses;      // measured_body_poses, every body incl. Cart, Pole
  std::map<std::string, Vector6d> body_velocities; // measured_body_velocities
  // measured_grasp: the gripper's grasp sensor for the object a scene carries (CarriedObject), filled by the
  // control system from the object's attach rule (exec/control_system.h): held 1 while the gripper holds it,
  // placed 1 once it was put down at its place pose; both 0 otherwise and in scenes without such an object.
  double grasp_held = 0.0, grasp_placed = 0.0;
};

struct PlantSpec {
  ArmType arm = ArmType::kKinovaGen3;
  SceneSpec scene;
  PlantOptions options;
};

class Plant {
 public:
  // Loads the robot's URDF (liburdfdom), adds the scene (every element's build(), in scene order), realizes the
  // system; state at start_arm_configuration(), object joints at 0, zero velocity, time 0. Throws
  // mcv::InputError for a bad URDF or scene (naming the element's field: "scene.door.radius: ...").
  explicit Plant(const PlantSpec& spec);
  ~Plant();
  Plant(const Plant&) = delete;
  Plant& operator=(const Plant&) = delete;
  std::unique_ptr<Plant> clone() const;  // independent system, same spec and state

  const PlantSpec& spec() const;
  int nq() const;     // all coordinates
  int n_arm() const;  // actuated arm joints (7)
  const std::vector<JointInfo>& joints() const;  // nq entries, in q order
  int joint_index(const std::string& name) const;  // throws mcv::InputError naming the valid joints
  std::vector<std::string> body_names() const;
  Eigen::VectorXd effort_limits() const;  // n_arm
  // Name of the end-effector frame: "end_effector_link" (Gen3), "panda_link8" (the Panda's flange).
  std::string ee_frame_name() const;
  // The arm configuration the plant starts in (n_arm): home, or, when a scene element sets an arm target (the
  // door's grasp), the inverse-kinematics solution from home that puts the target frame there (converged to
  // 1e-9 m and rad, or the constructor throws mcv::InputError naming the element).
  Eigen::VectorXd start_arm_configuration() const;
  // The scene's wrench sensors (e.g. "Grasp" of the door): [torque; force] in the world frame, about the point
  // the sensor documents, at the current state. wrench() throws mcv::InputError naming the known sensors.
  std::vector<std::string> wrench_sensor_names() const;
  Vector6d wrench(const std::string& sensor) const;

  // State.
  double time() const;
  void set_time(double t);
  Eigen::VectorXd q() const;
  Eigen::VectorXd qdot() const;
  void set_q(const Eigen::VectorXd& q);        // nq; throws on size mismatch
  void set_qdot(const Eigen::VectorXd& qdot);  // nq
  // The arm torques (n_arm) held in the state: those of the last advance(), zero initially. They determine
  // what weld_reaction() and measurements().ee_wrench read; set_applied_torques sets them without integrating
  // (e.g. to read a force sensor statically). Throws mcv::InputError on a size mismatch or a non-finite entry.
  Eigen::VectorXd applied_torques() const;
  void set_applied_torques(const Eigen::VectorXd& tau);

  // Dynamics at the current state. Torques tau are n_arm (object joints are unactuated).
  // M(q) qddot + bias(q, qdot) = [tau; 0] - damping(qdot) + f_scene(q, qdot) (+ weld constraint forces when
  // welded), f_scene the scene elements' force elements (the door's hinge and grasp bushing; none for the
  // cart-pole). bias_forces() and gravity_forces() are the rigid-body terms only; forward_dynamics includes
  // f_scene.
  Eigen::MatrixXd mass_matrix() const;          // nq x nq
  Eigen::VectorXd bias_forces() const;          // nq: Coriolis + centrifugal + gravity
  Eigen::VectorXd gravity_forces() const;       // nq: gravity only (the torques that hold the pose statically)
  Eigen::VectorXd forward_dynamics(const Eigen::VectorXd& tau) const;  // qddot, nq

  // Kinematics at the current state.
  Vector6d ee_pose() const;                     // end_effector_link (Gen3) / flange (Panda)
  Vector6d ee_twist() const;
  Eigen::MatrixXd ee_jacobian() const;          // 6 x nq
  Vector6d body_pose(const std::string& body) const;
  Vector6d body_velocity(const std::string& body) const;
  Eigen::MatrixXd body_jacobian(const std::string& body) const;  // 6 x nq, at the body frame origin
  Measurements measurements() const;
  // As measurements(), into `out`, reusing its containers (no map nodes are allocated after the first call on
  // the same plant). Same contents as measurements().
  void measurements(Measurements& out) const;

  // M, bias, gravity, J, pose, twist and Jdot qdot of the end effector (body empty) or of the named body, at the
  // current state, into `out` (see DynamicsTerms). Equal to what mass_matrix(), bias_forces(), gravity_forces(),
  // ee_jacobian()/body_jacobian(), ee_pose()/body_pose() and ee_twist()/body_velocity() return, at the cost of
  // one realization. Throws mcv::InputError for an unknown body.
  void evaluate_dynamics(DynamicsTerms& out, const std::string& body = "") const;
  // Sets q and qdot (nq each) in one call: as set_q(q) then set_qdot(qdot). Throws as they do.
  void set_state(const Eigen::VectorXd& q, const Eigen::VectorXd& qdot);
  IntegratorStatistics integrator_statistics() const;

  // Energy, for conservation tests.
  double kinetic_energy() const;
  double potential_energy() const;

  // Integrates from time() to t_end holding the torques tau constant (zero-order hold), with Simbody's
  // RungeKuttaMerson (or options.integrator) at options.integrator_accuracy, ending exactly at t_end. Throws
  // mcv::NumericalError if the integrator (or, for the explicit rules, a realization) fails.
  // A Simbody integrator (and its step-size history) carries over between calls; any set_q/set_qdot/set_time
  // restarts it. The explicit rules keep no history. Torques are applied as given: saturation at
  // effort_limits() is the controller's job.
  // Throws mcv::InputError for a wrong size of tau, a non-finite entry or t_end < time().
  void advance(const Eigen::VectorXd& tau, double t_end);

  // With weld_end_effector: the wrench [torque; force] (world frame, about the EE origin) that the arm applies
  // to the weld, i.e. what a force sensor between EE and environment reads. Zero without a weld.
  // The weld holds the end-effector frame at its pose in the home configuration; it is evaluated at the
  // current state with applied_torques(). measurements().ee_wrench is its negative.
  Vector6d weld_reaction() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mcv::models
