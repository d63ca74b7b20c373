#include "exec/success.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "controllers/pose_math.h"
#include "core/error.h"
#include "exec/task_spec.h"
#include "geometry/scene_collision.h"

namespace mcv::exec {
namespace {

CriterionCheck check(const std::string& name, double value, double threshold, const std::string& what) {
  CriterionCheck c;
  c.name = name;
  c.value = value;
  c.threshold = threshold;
  c.passed = std::isfinite(value) && value <= threshold;
  std::ostringstream s;
  s << what << " = " << value << " (limit " << threshold << ")";
  c.detail = s.str();
  return c;
}

}  // namespace

const char* to_string(SuccessStatus s) { return s == SuccessStatus::kSucceeded ? "succeeded" : "failed"; }

Json SuccessReport::to_json() const {
  Json list = Json::array();
  for (const auto& c : checks) {
    list.push_back({{"name", c.name}, {"passed", c.passed}, {"value", std::isfinite(c.value) ? Json(c.value) : Json()},
                    {"threshold", c.threshold}, {"detail", c.detail}});
  }
  return {{"status", to_string(status)}, {"checks", list}};
}

std::string SuccessReport::summary() const {
  std::ostringstream s;
  s << to_string(status) << "\n";
  for (const auto& c : checks) s << "  [" << (c.passed ? "pass" : "FAIL") << "] " << c.name << ": " << c.detail << "\n";
  return s.str();
}

SuccessReport evaluate_balance(const Trajectory& trajectory, const BalanceCriterion& criterion) {
  require(!trajectory.samples.empty(), "evaluate_balance: the trajectory is empty");
  const auto it = std::find(trajectory.joint_names.begin(), trajectory.joint_names.end(), criterion.pole_joint);
  require(it != trajectory.joint_names.end(),
          "evaluate_balance: the trajectory has no joint \"" + criterion.pole_joint + "\"");
  const auto pole = static_cast<Eigen::Index>(it - trajectory.joint_names.begin());

  const auto& samples = trajectory.samples;
  const models::Vector6d& start = samples.front().ee_pose;
  const Eigen::Matrix3d R0 = controllers::rotation_from_rpy(start[0], start[1], start[2]);
  const double t0 = samples.front().time;

  // Settling time: just after the last sample with |angle| >= tolerance (t0 if there is none).
  double settled_at = t0;
  double max_x = 0, max_y = 0, max_z = 0, max_rot = 0;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const TrajectorySample& s = samples[k];
    if (!(std::abs(s.q[pole]) < criterion.angle_tolerance)) {
      settled_at = k + 1 < samples.size() ? samples[k + 1].time : INFINITY;
    }
    const double dx = std::abs(s.ee_pose[3] - start[3]), dy = std::abs(s.ee_pose[4] - start[4]),
                 dz = std::abs(s.ee_pose[5] - start[5]);
    const double rot =
        controllers::orientation_error(controllers::rotation_from_rpy(s.ee_pose[0], s.ee_pose[1], s.ee_pose[2]), R0)
            .norm();
    // NaN-aware maxima: a non-finite sample makes the check fail.
    max_x = std::isnan(dx) || dx > max_x ? dx : max_x;
    max_y = std::isnan(dy) || dy > max_y ? dy : max_y;
    max_z = std::isnan(dz) || dz > max_z ? dz : max_z;
    max_rot = std::isnan(rot) || rot > max_rot ? rot : max_rot;
  }
  const double covered = samples.back().time - t0 + trajectory.control_period;
  const double final_y = std::abs(samples.back().ee_pose[4] - start[4]);

  SuccessReport report;
  report.checks.push_back(check("duration_shortfall", std::max(0.0, criterion.min_duration - covered), 0.0,
                                "seconds missing from the required run length"));
  report.checks.push_back(
      check("pole_settled", settled_at - t0, criterion.settle_time,
            "time after which |" + criterion.pole_joint + "| < " + std::to_string(criterion.angle_tolerance) +
                " rad holds to the end, s"));
  report.checks.push_back(check("ee_x", max_x, criterion.ee_xz_tolerance, "max |x - x0|, m"));
  report.checks.push_back(check("ee_z", max_z, criterion.ee_xz_tolerance, "max |z - z0|, m"));
  report.checks.push_back(
      check("ee_orientation", max_rot, criterion.ee_orientation_tolerance, "max rotation from the start, rad"));
  report.checks.push_back(check("ee_y_travel", max_y, criterion.ee_y_max_deviation, "max |y - y0|, m"));
  report.checks.push_back(check("ee_y_final", final_y, criterion.ee_y_final_tolerance, "final |y - y0|, m"));
  const bool ok = std::all_of(report.checks.begin(), report.checks.end(), [](const auto& c) { return c.passed; });
  report.status = ok ? SuccessStatus::kSucceeded : SuccessStatus::kFailed;
  return report;
}

SuccessReport evaluate_open_door(const Trajectory& trajectory, const OpenDoorCriterion& criterion,
                                 const models::PlantSpec& plant_spec) {
  require(!trajectory.samples.empty(), "evaluate_open_door: the trajectory is empty");
  const auto it = std::find(trajectory.joint_names.begin(), trajectory.joint_names.end(), criterion.hinge_joint);
  require(it != trajectory.joint_names.end(),
          "evaluate_open_door: the trajectory has no joint \"" + criterion.hinge_joint + "\"");
  const auto hinge = static_cast<Eigen::Index>(it - trajectory.joint_names.begin());
  models::Plant plant(plant_spec);
  plant.wrench(criterion.grasp_sensor);  // throws naming the plant's sensors
  const int n_arm = plant.n_arm();
  const Eigen::VectorXd effort = plant.effort_limits();
  const auto& joints = plant.joints();

  const double t0 = trajectory.samples.front().time;
  double opened_at = INFINITY, peak_angle = -INFINITY, peak_force = 0.0, peak_torque = 0.0;
  double closest = INFINITY;  // smallest distance of a limited arm joint to its limit
  std::string closest_joint = "none";
  int clipped_ticks = 0;  // ticks at which the controller clipped a torque: it asked for more than the limit
  for (const TrajectorySample& s : trajectory.samples) {
    clipped_ticks += std::any_of(s.saturated.begin(), s.saturated.end(), [](bool b) { return b; });
    const double angle = s.q[hinge];
    peak_angle = std::isnan(angle) || angle > peak_angle ? angle : peak_angle;
    if (angle >= criterion.min_angle && !std::isfinite(opened_at)) opened_at = s.time - t0;
    plant.set_state(s.q, s.qdot);
    const double force = plant.wrench(criterion.grasp_sensor).tail<3>().norm();
    peak_force = std::isnan(force) || force > peak_force ? force : peak_force;
    for (int i = 0; i < n_arm; ++i) {
      const double ratio = std::abs(s.tau[i]) / effort[i];
      peak_torque = std::isnan(ratio) || ratio > peak_torque ? ratio : peak_torque;
      const double room = std::min(s.q[i] - joints[i].lower, joints[i].upper - s.q[i]);
      if (std::isnan(room) || room < closest) {
        closest = room;
        closest_joint = joints[i].name;
      }
    }
  }
  const double covered = trajectory.samples.back().time - t0 + trajectory.control_period;

  SuccessReport report;
  report.checks.push_back(check("duration_shortfall", std::max(0.0, criterion.min_duration - covered), 0.0,
                                "seconds missing from the required run length"));
  report.checks.push_back(check("door_open_time", opened_at, covered,
                                "time until " + criterion.hinge_joint + " >= " +
                                    std::to_string(criterion.min_angle * 180 / M_PI) + " deg (peak " +
                                    std::to_string(peak_angle * 180 / M_PI) + " deg), s"));
  report.checks.push_back(check("grasp_force", peak_force, criterion.max_grasp_force,
                                "peak |force| of " + criterion.grasp_sensor + ", N"));
  report.checks.push_back(check("joint_torque", peak_torque, criterion.torque_limit_fraction,
                                "peak |tau_i| / effort limit_i over the arm's joints"));
  // The applied torques are clipped at the effort limits by every arm controller, so joint_torque alone cannot
  // see a design that demands more than the robot has: a clipped tick is the demand beyond the limit.
  report.checks.push_back(check("torque_saturation", clipped_ticks, 0.0,
                                "control ticks at which an arm torque was clipped at its effort limit"));
  report.checks.push_back(check("joint_limit_margin", std::max(0.0, criterion.joint_limit_margin - closest), 0.0,
                                "shortfall of the closest approach to a joint limit (" + closest_joint + ", " +
                                    std::to_string(closest) + ") below the margin " +
                                    std::to_string(criterion.joint_limit_margin)));
  const bool ok = std::all_of(report.checks.begin(), report.checks.end(), [](const auto& c) { return c.passed; });
  report.status = ok ? SuccessStatus::kSucceeded : SuccessStatus::kFailed;
  return report;
}

geometry::RunClearance run_clearance(models::Plant& plant, const geometry::SceneCollision& scene,
                                     const Trajectory& trajectory, double clearance) {
  std::vector<double> times;
  std::vector<Eigen::VectorXd> q, qdot;
  for (const TrajectorySample& s : trajectory.samples) {
    times.push_back(s.time);
    q.push_back(s.q);
    qdot.push_back(s.qdot);
  }
  return scene.check_run(plant, times, q, qdot, clearance);
}

std::string clearance_violation_text(const geometry::RunClearance& c, double clearance) {
  std::ostringstream what;
  what << c.violation_link << " to " << c.violation_obstacle << " at t = " << c.violation_time << " s"
       << (c.between_ticks ? " (between ticks)" : "") << ", distance " << c.violation_distance << " m below "
       << clearance << " m";
  return what.str();
}

SuccessReport evaluate_pick_and_place(const Trajectory& trajectory, const PickPlaceCriterion& criterion,
                                      const models::PlantSpec& plant_spec) {
  require(!trajectory.samples.empty(), "evaluate_pick_and_place: the trajectory is empty");
  models::Plant plant(plant_spec);
  const geometry::SceneCollision scene(plant);
  require(scene.carries(), "evaluate_pick_and_place: the scene carries no object (a pick_and_place element)");
  const geometry::RunClearance c = run_clearance(plant, scene, trajectory, criterion.clearance);
  const double t0 = trajectory.samples.front().time;
  const double covered = trajectory.samples.back().time - t0 + trajectory.control_period;
  SuccessReport report;
  report.checks.push_back(check("duration_shortfall", std::max(0.0, criterion.min_duration - covered), 0.0,
                                "seconds missing from the required run length"));
  report.checks.push_back(check("picked", std::isnan(c.pick_time) ? INFINITY : c.pick_time - t0, covered,
                                "time of the grasp (gripper at the pick pose, nearly at rest), s"));
  report.checks.push_back(check("placed", std::isnan(c.place_time) ? INFINITY : c.place_time - t0, covered,
                                "time of the release at the place pose after the grasp, s"));
  std::ostringstream what;
  if (c.violated) {
    what << "clearance shortfall: " << clearance_violation_text(c, criterion.clearance);
  } else {
    what << "clearance shortfall (continuous time; closest at ticks " << c.min_distance << " m, " << c.min_link
         << " to " << c.min_obstacle << " at t = " << c.min_time << " s), m";
  }
  report.checks.push_back(
      check("clearance", c.violated ? criterion.clearance - c.violation_distance : 0.0, 0.0, what.str()));
  const bool ok = std::all_of(report.checks.begin(), report.checks.end(), [](const auto& k) { return k.passed; });
  report.status = ok ? SuccessStatus::kSucceeded : SuccessStatus::kFailed;
  return report;
}

namespace {

CriterionCheck at_least(const std::string& name, double value, double threshold, const std::string& what) {
  CriterionCheck c = check(name, value, threshold, what);
  c.passed = std::isfinite(value) && value >= threshold;
  std::ostringstream s;
  s << what << " = " << value << " (at least " << threshold << ")";
  c.detail = s.str();
  return c;
}

void erase_under(const Eigen::Vector3d& tip, double radius, WipeMeasures& m) {
  for (std::size_t i = 0; i < m.cells.size(); ++i)
    if ((m.cells[i] - tip.head<2>()).norm() <= radius) m.erased[i] = true;
}

}  // namespace

WipeMeasures measure_wipe(const Trajectory& trajectory, const WipeCriterion& criterion,
                          const models::PlantSpec& plant_spec) {
  require(!trajectory.samples.empty(), "evaluate_wipe: the trajectory is empty");
  const models::WipeSpec* board = plant_spec.scene.find<models::WipeSpec>();
  require(board != nullptr, "evaluate_wipe: the scene has no wipe element (scene.wipe)");
  models::Plant plant(plant_spec);
  plant.wrench(criterion.contact_sensor);  // throws naming the plant's sensors
  WipeMeasures m;
  m.cells = board->mark_cells();
  m.erased.assign(m.cells.size(), false);
  const double low = criterion.band_low * criterion.desired_force, high = criterion.band_high * criterion.desired_force;
  double in_band = 0.0, force_sum = 0.0;
  int after_contact = 0;
  for (const TrajectorySample& s : trajectory.samples) {
    plant.set_state(s.q, s.qdot);
    const double fn = plant.wrench(criterion.contact_sensor)[5];
    const Eigen::Vector3d tip = plant.body_pose("Eraser").tail<3>();
    m.peak_force = std::isnan(fn) || fn > m.peak_force ? fn : m.peak_force;
    const int k = static_cast<int>(m.time.size());
    if (m.first_contact < 0 && fn > 0.0) m.first_contact = k;
    if (m.first_contact >= 0) {
      // The step from the previous tick counts with this tick's force (from the tick after first contact on).
      const double step = k > m.first_contact ? (tip - m.tip.back()).head<2>().norm() : 0.0;
      m.path_length += step;
      if (fn >= low && fn <= high) in_band += step;
      force_sum += fn;
      ++after_contact;
    }
    if (fn >= board->erase_force) erase_under(tip, board->eraser_radius, m);
    m.time.push_back(s.time);
    m.normal_force.push_back(fn);
    m.tip.push_back(tip);
  }
  const auto erased = std::count(m.erased.begin(), m.erased.end(), true);
  m.erased_fraction = m.cells.empty() ? 0.0 : static_cast<double>(erased) / static_cast<double>(m.cells.size());
  m.band_fraction = m.path_length > 0.0 ? in_band / m.path_length : 0.0;
  m.mean_force = after_contact > 0 ? force_sum / after_contact : 0.0;
  return m;
}

SuccessReport evaluate_wipe(const Trajectory& trajectory, const WipeCriterion& criterion,
                            const models::PlantSpec& plant_spec) {
  const WipeMeasures m = measure_wipe(trajectory, criterion, plant_spec);
  int clipped_ticks = 0;
  for (const TrajectorySample& s : trajectory.samples)
    clipped_ticks += std::any_of(s.saturated.begin(), s.saturated.end(), [](bool b) { return b; });
  const double t0 = trajectory.samples.front().time;
  const double covered = trajectory.samples.back().time - t0 + trajectory.control_period;
  const double F = criterion.desired_force;
  std::ostringstream band;
  band << "share of the " << m.path_length << " m wiping path after first contact with the normal force in ["
       << criterion.band_low * F << ", " << criterion.band_high * F << "] N";
  SuccessReport report;
  report.checks.push_back(check("duration_shortfall", std::max(0.0, criterion.min_duration - covered), 0.0,
                                "seconds missing from the required run length"));
  report.checks.push_back(at_least("erased_fraction", m.erased_fraction, criterion.min_erased_fraction,
                                   "share of the " + std::to_string(m.cells.size()) + " mark cells erased"));
  report.checks.push_back(at_least("force_band", m.band_fraction, criterion.min_band_fraction, band.str()));
  report.checks.push_back(check("peak_force", m.peak_force, criterion.max_force, "peak normal force, N"));
  report.checks.push_back(check("torque_saturation", clipped_ticks, 0.0,
                                "control ticks at which an arm torque was clipped at its effort limit"));
  const bool ok = std::all_of(report.checks.begin(), report.checks.end(), [](const auto& k) { return k.passed; });
  report.status = ok ? SuccessStatus::kSucceeded : SuccessStatus::kFailed;
  return report;
}

const std::vector<SuccessKind>& success_kinds() {
  static const std::vector<SuccessKind> kinds = [] {
    std::vector<SuccessKind> k;
    k.push_back({"balance",
                 {"pole_joint", "angle_tolerance", "settle_time", "ee_xz_tolerance", "ee_orientation_tolerance",
                  "ee_y_max_deviation", "ee_y_final_tolerance"},
                 [](const SuccessFieldReader& r, TaskSpec& t) {
                   BalanceCriterion& b = t.balance;
                   b.pole_joint = r.name("pole_joint", b.pole_joint);
                   b.angle_tolerance = r.number("angle_tolerance", b.angle_tolerance, true);
                   b.settle_time = r.number("settle_time", b.settle_time, false, true);
                   b.ee_xz_tolerance = r.number("ee_xz_tolerance", b.ee_xz_tolerance, true);
                   b.ee_orientation_tolerance = r.number("ee_orientation_tolerance", b.ee_orientation_tolerance, true);
                   b.ee_y_max_deviation = r.number("ee_y_max_deviation", b.ee_y_max_deviation, true);
                   b.ee_y_final_tolerance = r.number("ee_y_final_tolerance", b.ee_y_final_tolerance, true);
                   b.min_duration = t.duration;
                 },
                 [](const Trajectory& tr, const TaskSpec& t) { return evaluate_balance(tr, t.balance); },
                 // actuator_limits: catching the pole moves the light wrist joints fast (the builtin design with
                 // the dynamically consistent inverse drove Actuator5 to 114 % of its velocity limit; the
                 // velocity-weighted redundancy of PoseForceController keeps it inside, docs/CERTIFICATE.md).
                 {"actuator_limits"}});
    k.push_back({"open_door",
                 {"hinge_joint", "grasp_sensor", "min_angle_deg", "max_grasp_force", "torque_limit_fraction",
                  "joint_limit_margin"},
                 [](const SuccessFieldReader& r, TaskSpec& t) {
                   OpenDoorCriterion& d = t.open_door;
                   d.hinge_joint = r.name("hinge_joint", d.hinge_joint);
                   d.grasp_sensor = r.name("grasp_sensor", d.grasp_sensor);
                   d.min_angle = r.number("min_angle_deg", d.min_angle * 180 / M_PI, true) * M_PI / 180;
                   d.max_grasp_force = r.number("max_grasp_force", d.max_grasp_force, true);
                   d.torque_limit_fraction = r.number("torque_limit_fraction", d.torque_limit_fraction, true);
                   d.joint_limit_margin = r.number("joint_limit_margin", d.joint_limit_margin, false, true);
                   d.min_duration = t.duration;
                 },
                 [](const Trajectory& tr, const TaskSpec& t) {
                   return evaluate_open_door(tr, t.open_door, t.plant_spec());
                 },
                 {"actuator_limits"}});
    k.push_back({"pick_and_place",
                 {"clearance"},
                 [](const SuccessFieldReader& r, TaskSpec& t) {
                   t.pick_and_place.clearance = r.number("clearance", t.pick_and_place.clearance, false, true);
                   t.pick_and_place.min_duration = t.duration;
                 },
                 [](const Trajectory& tr, const TaskSpec& t) {
                   return evaluate_pick_and_place(tr, t.pick_and_place, t.plant_spec());
                 },
                 {"actuator_limits", "collision_free"}});
    k.push_back({"wipe",
                 {"contact_sensor", "desired_force", "min_erased_fraction", "band_low", "band_high",
                  "min_band_fraction", "max_force"},
                 [](const SuccessFieldReader& r, TaskSpec& t) {
                   WipeCriterion& w = t.wipe;
                   w.contact_sensor = r.name("contact_sensor", w.contact_sensor);
                   w.desired_force = r.number("desired_force", w.desired_force, true);
                   w.min_erased_fraction = r.number("min_erased_fraction", w.min_erased_fraction, false, true);
                   w.band_low = r.number("band_low", w.band_low, false, true);
                   w.band_high = r.number("band_high", w.band_high, true);
                   w.min_band_fraction = r.number("min_band_fraction", w.min_band_fraction, false, true);
                   w.max_force = r.number("max_force", w.max_force, true);
                   w.min_duration = t.duration;
                 },
                 [](const Trajectory& tr, const TaskSpec& t) { return evaluate_wipe(tr, t.wipe, t.plant_spec()); },
                 {"actuator_limits"}});
    return k;
  }();
  return kinds;
}

const SuccessKind* find_success_kind(const std::string& name) {
  for (const SuccessKind& k : success_kinds())
    if (k.name == name) return &k;
  return nullptr;
}

}  // namespace mcv::exec
