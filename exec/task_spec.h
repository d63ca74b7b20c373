#pragma once
// Task specifications (tasks/NAME.yaml, ARCHITECTURE.md "Task specification"). Layout:
//   name: balance                          (required)
//   description: words given to the designer   (required)
//   robot: kinova_gen3 | franka_panda      (required)
//   scene:                                 (optional; no objects when absent)
//     <kind>: {parameter: value, ...}     one per registered scene element kind (models/scene.h): cart_pole
//                                          {cart_mass, pole_mass, pole_length, uniform_pole, pin_damping}, door
//                                          {handle_x, ..., radius, radius_lower, radius_upper, ...}; every key
//                                          one of the kind's parameters, each in its documented range
//     boxes: [{name, center: [x, y, z], size: [sx, sy, sz]}]
//   initial_state:                         (optional)
//     arm: home | start | [q1, ..., qn]    (default home; start: Plant::start_arm_configuration(), where the
//                                           scene needs the arm, e.g. the door's grasp by inverse kinematics)
//     joints: {JointName: position}        (default: every object joint at 0)
//   control_rate: Hz                       (default 1000, at most kMaxControlRate)
//   duration: s                            (default 10; duration * control_rate at most kMaxControlTicks)
//   success: {kind: K, ...}                (required; K a registered success kind, exec/success.h, with its keys
//                                           and per-field defaults:
//             balance: pole_joint, angle_tolerance, settle_time, ee_xz_tolerance, ee_orientation_tolerance,
//                      ee_y_max_deviation, ee_y_final_tolerance
//             open_door: hinge_joint, grasp_sensor, min_angle_deg, max_grasp_force, torque_limit_fraction,
//                        joint_limit_margin
//             pick_and_place: clearance
//             wipe: contact_sensor, desired_force, min_erased_fraction, band_low, band_high,
//                   min_band_fraction, max_force)
//   generalisation: {trials: N, ranges: {parameter: [lo, hi]}}   (optional; parameters: generalisation_parameters)
//   uncertainty: {parameter: [lo, hi]}     (optional; scene parameters as for generalisation: the ranges the run
//                                           obligations sample, each containing the scene's value)
//   initial_set:                           (optional; the set sampled claims draw plant states from)
//     arm_position: rad                    (half-width about the initial arm configuration, every joint;
//                                           default 0.0002)
//     arm_velocity: rad/s                  (half-width about rest, every arm joint; default 0.001)
//     joints: {JointName: [lo, hi]}        (object joint positions; default [-|q0|, |q0|] with q0 the joint's
//                                           initial position, or [-0.01, 0.01] when q0 = 0)
//     joint_velocities: {JointName: [lo, hi]}   (object joint rates; default [-0.01, 0.01])
//   admissible_strategies:                 (optional; the benchmark harness's design stage, `mcverify bench`)
//     - {task_model: [model kinds], task_controller: [template names | none], tracking_controller: [names],
//        why: words}                      (kinds: linear, arm, arm_with_objects, placeholder, none; names must be
//                                           registered controller templates; a list may be a single name)
//   obligations: {obligation_name: {samples: N, confidence: 1 - beta, horizon: s, tolerance: x}}   (optional)
//     names must be registered obligations (exec/obligation.h); samples (1 .. verify::kMaxSampleCount) and
//     confidence (1 - beta, in (0.5, 1): verify::beta_from_confidence) are the minimum a certificate must use
//     (the checker enforces them); for sampled claims they must give epsilon = ln(1/beta)/N below
//     verify::kMaxCertifiedEpsilon (a bound that says something); tolerance only for obligations that have one.
// Every error names the file and the field, with the line where yaml-cpp knows it. Unknown keys at every level
// are errors that name the key, its line and the closest known key ("did you mean \"duration\"?").

#include <Eigen/Dense>
#include <cmath>
#include <map>
#include <utility>
#include <string>
#include <vector>

#include "exec/success.h"
#include "models/plant.h"

namespace mcv::exec {

struct GeneralisationRange {
  std::string parameter;  // e.g. "pole_mass", "initial_pole_angle"
  double lower = 0.0, upper = 0.0;
};

struct ObligationSettings {
  int samples = 100;         // i.i.d. samples for sampled claims
  double confidence = 0.99;  // 1 - beta
  double horizon = 0.0;      // s; 0 means the obligation's default (for most, the task's duration)
  double tolerance = NAN;    // NaN means the obligation's default (exec/obligation.h)
};

// Documented bounds of a task: control_rate at most kMaxControlRate, duration * control_rate at most
// kMaxControlTicks (one hour at 1 kHz: a run records every tick), sample counts and generalisation trials at most
// verify::kMaxSampleCount (10^6).
inline constexpr double kMaxControlRate = 100000.0;  // Hz
inline constexpr double kMaxControlTicks = 3.6e6;
// The integrator accuracy of a stiff scene's plant (plant_spec()).
// On the door pulled open by a constant 60 N for 1 s, 1e-4 ends within 1e-6 rad of 1e-6 at a quarter of the cost
// (3.5 times fewer realizations); a stuck door still needs ~15 steps per millisecond (the friction's slope).
inline constexpr double kStiffSceneAccuracy = 1e-4;

// The parameters generalisation.ranges may vary: the balance pole's initial angle (kInitialPoleAngle) and every
// numeric parameter of the task's scene elements (their registered SceneParameters), by its key ("pole_mass",
// "radius"), or as "<element>.<key>" ("door.mass") when two of the task's elements share the key.
inline constexpr const char* kInitialPoleAngle = "initial_pole_angle";
std::vector<std::string> generalisation_parameters(const models::SceneSpec& scene);

// A numeric scene parameter by its name as generalisation and uncertainty ranges write it ("radius",
// "door.radius"): the index of its element in scene.elements and the parameter; element < 0 when no element of
// the scene has it (or two do and the name is not qualified).
struct SceneParameterRef {
  int element = -1;
  const models::SceneParameter* parameter = nullptr;
};
SceneParameterRef find_scene_parameter(const models::SceneSpec& scene, const std::string& name);

// The box of plant states [q; qdot] that sampled claims draw from (see initial_set above).
struct InitialSetSpec {
  double arm_position = 0.0002;  // rad, half-width
  double arm_velocity = 0.001;   // rad/s, half-width
  std::map<std::string, std::pair<double, double>> joints;            // object joint position ranges
  std::map<std::string, std::pair<double, double>> joint_velocities;  // object joint rate ranges
};

// One strategy an expert accepts for the task: a design's task model kind, task controller and tracking controller
// must each be one of the listed ones ("none": no task model / no task controller). An expert's judgement made
// explicit, so that the harness's design stage is mechanical.
struct AdmissibleStrategy {
  std::vector<std::string> task_model;           // model kinds (controllers::model_kind) or "none"
  std::vector<std::string> task_controller;      // controller template names or "none"
  std::vector<std::string> tracking_controller;  // controller template names
  std::string why;                               // the judgement in words (reports)

  bool admits(const std::string& task_model_kind, const std::string& task_controller_name,
              const std::string& tracking_controller_name) const;
};

struct TaskSpec {
  std::string source;        // path it was loaded from
  std::string sha256;        // verify::canonical_sha256 of the file's text (the certificate's task_sha256)
  std::string name;
  std::string description;
  models::ArmType robot = models::ArmType::kKinovaGen3;
  models::SceneSpec scene;
  bool arm_at_home = true;
  bool arm_at_start = false;                    // initial_state.arm: start (then arm_at_home is false)
  Eigen::VectorXd initial_arm;                  // used when !arm_at_home
  std::map<std::string, double> initial_joints; // joint name -> position
  double control_rate = 1000.0;                 // Hz
  double duration = 10.0;                       // s
  std::string success_kind = "balance";
  BalanceCriterion balance;                     // when success_kind == "balance"
  OpenDoorCriterion open_door;                  // when success_kind == "open_door"
  PickPlaceCriterion pick_and_place;            // when success_kind == "pick_and_place"
  WipeCriterion wipe;                           // when success_kind == "wipe"
  int generalisation_trials = 10;
  std::vector<GeneralisationRange> generalisation;
  // What the task declares uncertain in its scene (uncertainty: {parameter: [lo, hi]}): the run obligations
  // (task_success and those judging its runs) draw each sample's scene values uniformly from these ranges as
  // well as its initial state; the scene's own values are the truth the gated run meets. Each range contains the
  // scene's value and its ends are admissible scenes.
  std::vector<GeneralisationRange> uncertainty;
  std::map<std::string, ObligationSettings> obligations;
  InitialSetSpec initial_set;
  std::vector<AdmissibleStrategy> admissible_strategies;  // empty: the task names none

  double control_period() const { return 1.0 / control_rate; }
  // The plant this task runs on: robot, scene, default options except the integrator, which is the explicit
  // Heun rule with fixed_step = control_period() (PlantOptions; accuracy in benchmarks/RESULTS.md "Executor"),
  // or, for a stiff scene (SceneSpec::stiff(), the door), RungeKutta3 at kStiffSceneAccuracy with steps of at
  // most control_period().
  models::PlantSpec plant_spec() const;
  // The task with its uncertain scene parameters (uncertainty, in order) set to `values`. Throws InputError for a
  // wrong count or a value the element refuses.
  TaskSpec with_scene_values(const Eigen::VectorXd& values) const;
  // The scene's own values of the uncertain parameters (uncertainty's order).
  Eigen::VectorXd scene_values() const;
  // Sets the plant to the task's initial state (arm configuration, object joints, zero velocity, time 0).
  // Throws mcv::InputError naming the joint when the plant has no joint of that name.
  void apply_initial_state(models::Plant& plant) const;
  // The initial-state set of sampled claims as a box [lower, upper] of plant states x = [q; qdot] (2 nq), built
  // from initial_set about the task's initial state. Throws mcv::InputError naming the field when a joint is
  // not one of the plant's object joints.
  void initial_box(const models::Plant& plant, Eigen::VectorXd& lower, Eigen::VectorXd& upper) const;
};

// Loads and validates a task file. A scene with collision obstacles must leave the arm's start configuration clear
// of them (geometry::check_start_clear; the error names the obstacle's field). Throws mcv::InputError "<path>: field \"scene.cart_pole.cart_mass\" (line 9):
// expected a positive number, found \"abc\"" and the like.
TaskSpec load_task_spec(const std::string& path);

}  // namespace mcv::exec
