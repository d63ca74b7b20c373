#pragma once
// Machine-checkable success criteria of tasks, evaluated on a recorded trajectory.

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "core/io.h"
#include "exec/executor.h"
#include "geometry/scene_collision.h"

namespace mcv::exec {

struct TaskSpec;

// Balance (tasks/balance.yaml): the pole settles and stays upright while the end effector holds its pose.
// Deviations are measured from the first sample's end-effector pose; "settle" means |angle| < angle_tolerance
// from some time <= settle_time to the end of the run.
struct BalanceCriterion {
  std::string pole_joint = "PolePin";
  double angle_tolerance = 0.02;          // rad
  double settle_time = 3.0;               // s after the start
  double ee_xz_tolerance = 0.01;          // m, max |x - x0| and |z - z0| over the run
  double ee_orientation_tolerance = 0.02; // rad, max angle between R(t) and R(0) over the run
  double ee_y_max_deviation = 0.08;       // m, max |y - y0| over the run (the cart's travel)
  double ee_y_final_tolerance = 0.01;     // m, |y - y0| at the last sample
  double min_duration = 0.0;              // s: the run must cover at least this long (0: any)
};

// Open the door (tasks/open_door.yaml, issue 11): the door opens by min_angle within the run, the grasp force
// stays bounded, the arm's torques within the URDF effort limits and its joints off their limits.
struct OpenDoorCriterion {
  std::string hinge_joint = "DoorHinge";
  std::string grasp_sensor = "Grasp";     // a wrench sensor of the plant (models::Plant::wrench)
  double min_angle = 80.0 * M_PI / 180;   // rad (success.min_angle_deg in the task file)
  double max_grasp_force = 80.0;          // N, peak |force| of the grasp sensor
  double torque_limit_fraction = 1.0;     // peak |tau_i| / effort_i at most this
  double joint_limit_margin = 0.01;       // rad (or m): every limited arm joint stays this far inside
  double min_duration = 0.0;              // s: the run must cover at least this long (0: any)
};

// Safe pick and place (tasks/pick_and_place.yaml, issue 10): the scene's carried object is attached at the grasp
// pose and detached at the place pose (models::CarriedObject's rule: within its position and orientation
// tolerances, nearly at rest), and every distance between the arm (with the object while held) and the scene's
// obstacles stays >= clearance in continuous time (geometry::SceneCollision::check_run).
struct PickPlaceCriterion {
  double clearance = 0.03;   // m, d_min
  double min_duration = 0.0; // s: the run must cover at least this long (0: any)
};

// Wipe the board (tasks/wipe.yaml, issue 11): with F the desired normal force, at least min_erased_fraction of
// the scene's mark cells erased (models::WipeSpec: the eraser's tip within eraser_radius of a cell's centre with a
// normal force >= erase_force at a recorded tick), the normal force within [band_low F, band_high F] over at
// least min_band_fraction of the tip's path over the board (horizontal length) after first contact, and the peak
// normal force at most max_force.
struct WipeCriterion {
  std::string contact_sensor = "Contact";  // a wrench sensor of the plant; its force z is the normal force
  double desired_force = 5.0;              // N, F
  double min_erased_fraction = 0.95;
  double band_low = 0.5, band_high = 2.0;  // multiples of F
  double min_band_fraction = 0.9;
  double max_force = 30.0;                 // N
  double min_duration = 0.0;               // s: the run must cover at least this long (0: any)
};

struct CriterionCheck {
  std::string name;      // e.g. "pole_settled", "ee_x"
  bool passed = false;
  double value = 0.0;    // the measured quantity
  double threshold = 0.0;
  std::string detail;    // human-readable, with units
};

enum class SuccessStatus { kSucceeded, kFailed };
const char* to_string(SuccessStatus s);  // "succeeded" | "failed"

struct SuccessReport {
  SuccessStatus status = SuccessStatus::kFailed;
  std::vector<CriterionCheck> checks;
  Json to_json() const;                  // {"status", "checks": [{"name", "passed", "value", "threshold", "detail"}]}
  std::string summary() const;           // one line per check
};

// Throws mcv::InputError when the trajectory is empty or lacks the pole joint.
SuccessReport evaluate_balance(const Trajectory& trajectory, const BalanceCriterion& criterion);

// Checks door_open_time (first time the hinge reaches min_angle, limit: the run's end), grasp_force (peak
// |force| of the grasp sensor, computed from every recorded state [q; qdot] on a plant built from `plant`: the
// bushing's force is a function of the state), joint_torque (peak max_i |tau_i| / effort_i), torque_saturation
// (ticks at which the controller clipped a torque at its effort limit; none allowed) and joint_limit_margin (shortfall of the closest approach to a limit below the margin). Throws mcv::InputError
// when the trajectory is empty, lacks the hinge joint, or the plant has no such sensor.
SuccessReport evaluate_open_door(const Trajectory& trajectory, const OpenDoorCriterion& criterion,
                                 const models::PlantSpec& plant);

// Checks picked (time of the attach), placed (time of the detach after it) and clearance (the first distance
// below the clearance, naming the link, the obstacle, the time and the distance; 0 when none). Throws
// mcv::InputError when the trajectory is empty or the scene carries no object.
SuccessReport evaluate_pick_and_place(const Trajectory& trajectory, const PickPlaceCriterion& criterion,
                                      const models::PlantSpec& plant);

// What a recorded wiping run did, recomputed from its states on the task's plant: per tick the normal force (N)
// and the tip's world position, the cells erased (in WipeSpec::mark_cells() order), and the figures the
// criterion judges. first_contact is the index of the first tick with a positive normal force (-1: none).
struct WipeMeasures {
  std::vector<double> time, normal_force;
  std::vector<Eigen::Vector3d> tip;
  std::vector<Eigen::Vector2d> cells;
  std::vector<bool> erased;
  int first_contact = -1;
  double erased_fraction = 0.0;
  double band_fraction = 0.0;   // of the path length after first contact (0 when the tip did not move)
  double path_length = 0.0;     // m, horizontal, after first contact
  double peak_force = 0.0;      // N
  double mean_force = 0.0;      // N, over the ticks after first contact
};
// Throws mcv::InputError when the trajectory is empty, the plant's scene has no wipe element or no such sensor.
WipeMeasures measure_wipe(const Trajectory& trajectory, const WipeCriterion& criterion,
                          const models::PlantSpec& plant);
// Checks erased_fraction, force_band, peak_force and torque_saturation (ticks at which a torque was clipped).
SuccessReport evaluate_wipe(const Trajectory& trajectory, const WipeCriterion& criterion,
                            const models::PlantSpec& plant);

// The continuous-time clearance of a recorded run (geometry::SceneCollision::check_run on its ticks, from the
// carried object's resting phase) on `plant` (built from the task's plant spec; its state is changed), and the
// first violation in words: "<link> to <obstacle> at t = <t> s [(between ticks)], distance <d> m below <c> m".
geometry::RunClearance run_clearance(models::Plant& plant, const geometry::SceneCollision& scene,
                                     const Trajectory& trajectory, double clearance);
std::string clearance_violation_text(const geometry::RunClearance& c, double clearance);

// The fields of one task's success: mapping, read for a success kind (implemented by the task reader, whose
// errors name the file, field and line). Absent or null keys give the fallback.
class SuccessFieldReader {
 public:
  virtual ~SuccessFieldReader() = default;
  // positive: > 0; nonnegative: >= 0.
  virtual double number(const std::string& key, double fallback, bool positive, bool nonnegative = false) const = 0;
  virtual std::string name(const std::string& key, const std::string& fallback) const = 0;
};

// A registered success kind (success.kind in a task file): its keys besides kind, how they are read into the
// task, and its evaluation on a recorded trajectory of the task. The task reader and evaluate_task loop over
// this registry.
struct SuccessKind {
  std::string name;
  std::vector<std::string> keys;
  std::function<void(const SuccessFieldReader&, TaskSpec&)> read;
  std::function<SuccessReport(const Trajectory&, const TaskSpec&)> evaluate;
  // Obligations a task of this kind brings beyond exec::kTaskObligations (exec/obligation.h), e.g. actuator_limits.
  std::vector<std::string> obligations;
};
const std::vector<SuccessKind>& success_kinds();
const SuccessKind* find_success_kind(const std::string& name);  // nullptr when unknown

}  // namespace mcv::exec
