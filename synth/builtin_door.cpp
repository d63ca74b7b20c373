// The builtin designer's open-door expertise (issue 11), from the conversation alone: the opening's door scene
// (the handle, the hinge's line, the radius only as a range), the open_door criterion (angle, grasp force, the
// joints' position limits) and the arm's chain at the start (the joints' axes, as the measurement list gives them).
//
// Strategy (the original study's compliant door opening):
//   task controller   CartesianInterpolationController: the start pose turned on an arc about the hinge estimated
//                     from the middle of the stated radius range, by an angle chosen so that the door reaches the
//                     criterion's angle plus a margin even on the largest radius (where the handle lags: the
//                     target point's angle about that hinge), timed by knots: each twentieth of the arc takes
//                     the time its most demanding joint needs along the posture path below at a fraction
//                     (speed_budget) of its velocity limit, within what the run leaves (the joints' speeds
//                     differ along the arc by a factor of several: the wrist's are highest where the hand turns
//                     near the wrist's alignment, so one profile for the whole arc is either too slow or too fast);
//   tracking          CartesianStiffnessController on the arm model alone (the scene's radius is unknown): soft
//                     translation, so the door's own constraint takes up the radius error within the grasp-force
//                     bound, damped at 2/3 s of the stiffness (the latch holds the door until the target leads by
//                     ~0.1 m, then lets go: the catch-up's speed is the spring force over the damping); rotation at
//                     the documented sampled-data-safe default; a null-space posture spring
//                     towards a joint path planned offline on the chain's kinematics along the same arc, each step
//                     moving the arm's self-motion away from the joints' position limits (the wrist's Actuator6
//                     otherwise runs past its limit while the gripper turns with the handle).

#include <algorithm>
#include <cmath>
#include <regex>
#include <sstream>

#include "controllers/path_controllers.h"
#include "core/format.h"
#include "synth/answer_text.h"
#include "synth/builtin_designer.h"

namespace mcv::synth {
namespace {

using answer::block;
using answer::num;
constexpr auto& vec = answer::list;

Eigen::Matrix3d rpy_rotation(const Eigen::VectorXd& pose) {
  return (Eigen::AngleAxisd(pose[2], Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pose[1], Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(pose[0], Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Vector3d rotation_vector(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd a(R);
  return a.angle() * a.axis();
}

constexpr auto& to_number = answer::number;

constexpr int kPathSteps = 20;          // posture table rows - 1
constexpr double kEstimateShare = 0.5;  // the hinge estimate: this far into the stated radius range
constexpr double kStartTime = 0.2;      // s, the path waits this long (the loop settles on the grasp)
constexpr double kSettleTime = 0.5;     // s, left at the end of the run for the door to come to its angle
constexpr double kMinOpenTime = 3.0;    // s, the shortest arc however fast the joints could go
constexpr double kMaxDampingRatio = 1.0;  // s, translational damping / stiffness at most
constexpr double kMaxDoorRate = 0.6;      // rad/s, the arc's fastest turn
constexpr double kNullStiffness = 50.0, kNullDamping = 10.0;  // 1/s^2, 1/s per unit inertia

}  // namespace

void BuiltinDesigner::read_door(const std::string& opening) {
  static const std::regex scene_re(
      R"re(Scene: a door on a vertical hinge "([^"]+)"[^\n]*? the handle at \(([-+0-9.eE]+), ([-+0-9.eE]+)\) m at height ([-+0-9.eE]+) m, the hinge at \([^)]*- r\) with the radius r only known to lie in \[([-+0-9.eE]+), ([-+0-9.eE]+)\] m)re");
  static const std::regex crit_re(
      R"re(Success criterion \(open_door\): \S+ at least ([-+0-9.eE]+) deg within the ([-+0-9.eE]+) s run; peak grasp force \(sensor "[^"]+"\) at most ([-+0-9.eE]+) N[^\n]*inside them \(([^\n]*)\n)re");
  static const std::regex limit_re(R"((\S+) \[([-+0-9.eE]+), ([-+0-9.eE]+)\] rad)");
  static const std::regex ee_re(R"(- measured_ee_pose: [^\n]*: \[([^\]]*)\])");
  std::smatch m, c, e;
  if (!std::regex_search(opening, m, scene_re) || !std::regex_search(opening, c, crit_re) ||
      !std::regex_search(opening, e, ee_re))
    return;
  DoorPlan d = door_;
  d.hinge_joint = m.str(1);
  d.handle = Eigen::Vector3d(to_number(m.str(2)), to_number(m.str(3)), to_number(m.str(4)));
  d.r_lower = to_number(m.str(5));
  d.r_upper = to_number(m.str(6));
  d.min_angle_deg = to_number(c.str(1));
  d.duration = to_number(c.str(2));
  d.max_grasp_force = to_number(c.str(3));
  d.limits.clear();
  const std::string limits = c.str(4);
  for (auto it = std::sregex_iterator(limits.begin(), limits.end(), limit_re); it != std::sregex_iterator(); ++it)
    d.limits.push_back({(*it).str(1), Eigen::Vector2d(to_number((*it).str(2)), to_number((*it).str(3)))});
  d.velocity_limits = stated_velocity_limits(opening);
  std::string pose = e.str(1);
  for (char& ch : pose)
    if (ch == ',') ch = ' ';
  std::istringstream in(pose);
  std::vector<double> v;
  for (double x; in >> x;) v.push_back(x);
  if (v.size() != 6 || !d.handle.allFinite() || !(d.r_upper >= d.r_lower && d.r_lower > 0.0)) return;
  d.start_pose = Eigen::Map<Eigen::VectorXd>(v.data(), 6);
  d.seen = true;
  if (!door_.seen) {
    door_ = d;
  } else {  // later openings: the same door; keep what the parameter dialogue tuned
    d.goal_margin_deg = door_.goal_margin_deg;
    d.translational_stiffness = door_.translational_stiffness;
    d.damping_ratio = door_.damping_ratio;
    d.speed_budget = door_.speed_budget;
    d.parameter_rounds = door_.parameter_rounds;
    door_ = d;
  }
}

void BuiltinDesigner::plan_door() {
  DoorPlan& d = door_;
  d.planned = false;
  const Eigen::Index n = chain_.q0.size();
  if (!d.seen || n == 0 || chain_.axis.size() != static_cast<std::size_t>(n)) return;
  const double r_est = d.r_lower + kEstimateShare * (d.r_upper - d.r_lower);
  const Eigen::Vector3d center = d.handle - Eigen::Vector3d(0.0, r_est, 0.0);
  const Eigen::Vector3d hinge_far = d.handle - Eigen::Vector3d(0.0, d.r_upper, 0.0);
  // The door angle about the farthest hinge of the point the arc puts the handle at after turning theta.
  auto reached = [&](double theta) {
    const Eigen::Vector3d f = center + Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()) * (d.handle - center);
    const Eigen::Vector3d r = f - hinge_far;
    return std::atan2(-r.x(), r.y());
  };
  const double goal = (d.min_angle_deg + d.goal_margin_deg) * M_PI / 180.0;
  double lo = goal, hi = M_PI;  // reached(theta) <= theta for the farther hinge, increasing
  for (int it = 0; it < 100; ++it) (reached(0.5 * (lo + hi)) < goal ? lo : hi) = 0.5 * (lo + hi);
  d.arc_deg = 0.5 * (lo + hi) * 180.0 / M_PI;

  // Limited joints: index, middle and half range.
  std::vector<std::pair<int, Eigen::Vector2d>> limited;
  for (const auto& [name, range] : d.limits)
    for (Eigen::Index i = 0; i < n; ++i)
      if (static_cast<std::size_t>(i) < chain_.names.size() && chain_.names[i] == name)
        limited.push_back({static_cast<int>(i), range});
  const Eigen::Matrix3d R0 = rpy_rotation(d.start_pose);
  const Eigen::Vector3d p0 = d.start_pose.tail<3>();
  d.postures.assign(1, chain_.q0);
  d.worst_limit_margin = INFINITY;
  Eigen::VectorXd dq = Eigen::VectorXd::Zero(n);
  for (int k = 1; k <= kPathSteps; ++k) {
    const Eigen::Matrix3d Rz =
        Eigen::AngleAxisd(d.arc_deg * M_PI / 180.0 * k / kPathSteps, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Matrix3d R_goal = Rz * R0;
    const Eigen::Vector3d p_goal = center + Rz * (p0 - center);
    // Damped least squares on the chain's kinematics from the last step's joints; in the pose task's null space a
    // gradient step on sum ((q_i - mid_i) / half_i)^2 over the limited joints moves the self-motion away from them.
    Eigen::VectorXd x = dq;
    double err_norm = INFINITY;
    for (int it = 0; it < 200; ++it) {
      Eigen::Matrix3d R;
      Eigen::Vector3d p;
      Eigen::MatrixXd J;
      chain_.kinematics(x, R, p, J);
      Eigen::VectorXd err(6);
      err << rotation_vector(R_goal * R.transpose()), p_goal - p;
      err_norm = err.norm();
      const Eigen::MatrixXd Jp = J.transpose() * (J * J.transpose() + 1e-8 * Eigen::MatrixXd::Identity(6, 6)).inverse();
      Eigen::VectorXd grad = Eigen::VectorXd::Zero(n);
      for (const auto& [i, range] : limited) {
        const double mid = 0.5 * (range[0] + range[1]), half = 0.5 * (range[1] - range[0]);
        grad[i] = 2.0 * (chain_.q0[i] + x[i] - mid) / (half * half);
      }
      x += Jp * err - 0.02 * (grad - Jp * (J * grad));
    }
    if (!(err_norm < 1e-6)) break;  // beyond the chain's reach: the last posture stands for the rest
    dq = x;
    d.postures.push_back(chain_.q0 + dq);
  }
  d.reached_rows = static_cast<int>(d.postures.size());
  while (static_cast<int>(d.postures.size()) <= kPathSteps) d.postures.push_back(d.postures.back());
  for (const Eigen::VectorXd& q : d.postures)
    for (const auto& [i, range] : limited)
      d.worst_limit_margin = std::min(d.worst_limit_margin, std::min(q[i] - range[0], range[1] - q[i]));
  time_door_path();
  d.planned = true;
}

// Each joint's speed limit in chain order, from the prompt's list (1 rad/s for a joint it does not name).
Eigen::VectorXd BuiltinDesigner::door_velocity_weights() const {
  Eigen::VectorXd v = Eigen::VectorXd::Ones(chain_.q0.size());
  for (const auto& [name, limit] : door_.velocity_limits)
    for (Eigen::Index i = 0; i < v.size(); ++i)
      if (static_cast<std::size_t>(i) < chain_.names.size() && chain_.names[i] == name && limit > 0.0) v[i] = limit;
  return v;
}

// The arc's timing: each joint's speed along the posture path is its rows' difference over the time between them,
// so each of the kPathSteps segments gets the time its most demanding joint needs at speed_budget of its velocity
// limit (and at least the time that keeps the door's rate at kMaxDoorRate), the first and last half as long again
// (the knots' interpolation starts and ends at rest); scaled down to what the run leaves when that is longer. The
// planned usage is then read off the path controller's own progress.
void BuiltinDesigner::time_door_path() {
  DoorPlan& d = door_;
  const Eigen::VectorXd vmax = door_velocity_weights();
  const int m = kPathSteps;
  const double arc = d.arc_deg * M_PI / 180.0;
  Eigen::VectorXd dt(m);
  for (int k = 0; k < m; ++k) {
    const double full_speed = (d.postures[k + 1] - d.postures[k]).cwiseAbs().cwiseQuotient(vmax).maxCoeff();
    // A segment beyond the chain's reach (no posture row of its own) takes as long as the last one within it.
    dt[k] = k + 1 >= d.reached_rows && k > 0 ? dt[k - 1]
                                             : std::max(full_speed / d.speed_budget, arc / m / kMaxDoorRate);
  }
  dt[0] *= 1.5, dt[m - 1] *= 1.5;
  const double longest = std::max(kMinOpenTime, d.duration - kStartTime - kSettleTime);
  dt *= std::clamp(longest / dt.sum(), kMinOpenTime / dt.sum(), 1.0);
  d.knot_times.resize(m + 1);
  d.knot_times[0] = 0.0;
  for (int k = 0; k < m; ++k) d.knot_times[k + 1] = std::round((d.knot_times[k] + dt[k]) * 1000.0) / 1000.0;
  d.open_time = d.knot_times[m];
  controllers::CartesianPath path;
  path.center = Eigen::Vector3d::Zero(), path.start_pose = Eigen::Matrix<double, 6, 1>::Zero();
  path.duration = d.open_time, path.profile = "knots", path.knot_times = d.knot_times;
  const controllers::CartesianInterpolationController timing(path);
  d.planned_usage = 0.0;
  for (int i = 0; i <= 4000; ++i) {
    double s = 0.0, s_dot = 0.0;
    timing.progress(d.open_time * i / 4000.0, s, s_dot);
    const int k = std::min(m - 1, static_cast<int>(s * m));
    d.planned_usage = std::max(
        d.planned_usage, ((d.postures[k + 1] - d.postures[k]).cwiseAbs().cwiseQuotient(vmax) * m * s_dot).maxCoeff());
  }
}

std::string BuiltinDesigner::door_task_controller_block() const {
  const DoorPlan& d = door_;
  const double r_est = d.r_lower + kEstimateShare * (d.r_upper - d.r_lower);
  const Eigen::Vector3d center = d.handle - Eigen::Vector3d(0.0, r_est, 0.0);
  std::ostringstream o;
  o << "import numpy as np\n"
    << "# The handle's arc about the hinge estimated at r = " << num(r_est) << " m (the middle of the stated range),\n"
    << "# turned by " << format_number(d.arc_deg, 4) << " deg: on the largest radius (" << num(d.r_upper)
    << " m) the handle then reaches " << num(d.min_angle_deg + d.goal_margin_deg) << " deg\n"
    << "task_controller = CartesianInterpolationController(center=np.array(" << vec(center) << "),\n"
    << "                                                   start_pose=np.array(" << vec(d.start_pose) << "),\n"
    << "                                                   angle=" << num(d.arc_deg * M_PI / 180.0)
    << ", axis=np.array([0, 0, 1]),\n"
    << "                                                   duration=" << num(d.open_time) << ", start_time="
    << num(kStartTime) << ", profile=\"knots\",\n"
    << "                                                   knot_times=np.array(" << vec(d.knot_times) << "))\n";
  return o.str();
}

std::string BuiltinDesigner::door_tracking_controller_block() const {
  const double kt = door_.translational_stiffness, kd = door_.damping_ratio;
  std::ostringstream o;
  o << "import numpy as np\n"
    << "# Soft translation (the door's constraint corrects the radius error), rotation at the sampled-data-safe\n"
    << "# default, and a null-space posture spring (the posture path comes in the tracking converter)\n"
    << "tracking_controller = CartesianStiffnessController(tracking_model,\n"
    << "    cartesian_stiffness=np.array([10, 10, 10, " << num(kt) << ", " << num(kt) << ", " << num(kt) << "]),\n"
    << "    cartesian_damping=np.array([0.07, 0.07, 0.07, " << num(kt * kd) << ", " << num(kt * kd) << ", "
    << num(kt * kd) << "]),\n"
    << "    nullspace_stiffness=" << num(kNullStiffness) << ", nullspace_damping=" << num(kNullDamping) << ")\n";
  return o.str();
}

std::string BuiltinDesigner::door_strategy_answer() const {
  const DoorPlan& d = door_;
  const double r_est = d.r_lower + kEstimateShare * (d.r_upper - d.r_lower);
  return "Opening a door is an interaction task: the handle is tied to a circle about a hinge whose radius I know "
         "only to lie in [" + num(d.r_lower) + ", " + num(d.r_upper) + "] m, so a stiff position-controlled arc "
         "would fight the door's constraint with large grasp forces and joint torques. The task level is a "
         "Cartesian path: the start pose turned about the hinge estimated at r = " + num(r_est) +
         " m (the middle of the range) by " + format_number(d.arc_deg, 4) +
         " deg, which on the largest radius still brings the door to " + num(d.min_angle_deg + d.goal_margin_deg) +
         " deg (the handle lags on a larger circle), over " + num(d.open_time) +
         " s timed by knots: the joint path below needs the wrist far faster on some stretches of the arc than on "
         "others, so each twentieth of the arc gets the time its most demanding joint needs at " +
         format_number(d.speed_budget, 2) + " of its velocity limit (planned peak " +
         format_number(d.planned_usage, 2) + "; the latch's release and the radius error add to it). The tracking "
         "level is a Cartesian stiffness, soft in translation (" +
         num(d.translational_stiffness) + " N/m, damped at " + num(d.translational_stiffness * d.damping_ratio) +
         " N s/m so that the catch-up when the latch lets go stays slow: a 0.1 m radius error costs " +
         num(d.translational_stiffness * (d.r_upper - r_est)) + " N, well inside the " + num(d.max_grasp_force) +
         " N bound) on the arm model alone (the scene's radius is unknown, so no door model), with gravity and "
         "Coriolis compensation. Turning the gripper with the handle drives the wrist towards its limits, so the "
         "redundant arm's null space gets a posture spring towards a joint path I planned on the chain's "
         "kinematics along the same arc, moving the self-motion away from the joints' position limits (closest "
         "planned approach " + format_number(d.worst_limit_margin, 3) + " rad).\n\n" +
         block("task_model", "task_model = setup_placeholder_model()\n") +
         block("tracking_model", "tracking_model = setup_arm_model(arm_type)\n") +
         block("task_controller", door_task_controller_block()) +
         block("tracking_controller", door_tracking_controller_block());
}

std::string BuiltinDesigner::door_tracking_converter() const {
  const DoorPlan& d = door_;
  std::ostringstream o;
  o << "import numpy as np\n"
    << "def target_pose(task_pose):\n"
    << "    return task_pose\n"
    << "\n"
    << "def target_twist(task_twist):\n"
    << "    return task_twist\n"
    << "\n"
    << "def nullspace_posture(task_progress):\n"
    << "    # Joint path planned offline along the arc (the chain's kinematics from the start pose's joint axes),\n"
    << "    # one row per 1/" << kPathSteps << " of the progress, interpolated linearly\n"
    << "    P = np.array([";
  for (std::size_t k = 0; k < d.postures.size(); ++k)
    o << (k ? ",\n                  " : "") << vec(d.postures[k]);
  o << "])\n"
    << "    u = task_progress[0] * " << kPathSteps << "\n"
    << "    q = P[0]\n"
    << "    for i in range(" << kPathSteps << "):\n"
    << "        q = q + np.clip(u - i, 0.0, 1.0) * (P[i + 1] - P[i])\n"
    << "    return q\n";
  return o.str();
}

std::string BuiltinDesigner::door_data_flow_answer() const {
  return "The path's pose and twist are the stiffness controller's target; the null-space posture follows the "
         "planned joint path with the path's progress. The task controller reads the time itself (no task "
         "converter functions: its optional time input stays unwired).\n\n" +
         block("task_converter", "import numpy as np\n# no functions: the path's clock is the measured time\n") +
         block("tracking_converter", door_tracking_converter());
}

std::string BuiltinDesigner::door_metrics() const {
  std::ostringstream o;
  o << "import numpy as np\n"
    << "def door_angle_deg(measured_joint_states):\n"
    << "    return measured_joint_states[\"" << door_.hinge_joint << "\"][\"positions\"][0] * 180.0 / np.pi\n"
    << "\n"
    << "def grasp_force(measured_ee_wrench):\n"
    << "    return np.linalg.norm(measured_ee_wrench[3:6])\n";
  for (const auto& [name, range] : door_.limits)
    for (std::size_t i = 0; i < chain_.names.size(); ++i)
      if (chain_.names[i] == name)
        o << "\n"
          << "def limit_margin_" << name << "(measured_arm_position):\n"
          << "    return min(measured_arm_position[" << i << "] - (" << num(range[0]) << "), " << num(range[1])
          << " - measured_arm_position[" << i << "])\n";
  return o.str();
}

std::string BuiltinDesigner::door_parameters_answer(const std::string& evidence,
                                                   const std::vector<std::string>& failed) {
  auto has = [&](const std::string& n) { return std::find(failed.begin(), failed.end(), n) != failed.end(); };
  if (failed.empty())
    return "Every success check passed and the verifier raised no finding, so I keep the design and name the "
           "metrics to watch.\n\n" +
           block("metrics", door_metrics());
  ++door_.parameter_rounds;
  std::vector<std::string> reasons;
  if (has("joint_limit_margin")) {
    door_.goal_margin_deg -= 1.5;
    reasons.push_back("a joint came too close to its limit: a shorter arc (the door aimed at " +
                      num(door_.min_angle_deg + door_.goal_margin_deg) + " deg on the largest radius)");
  } else if (has("door_open_time")) {
    door_.goal_margin_deg += 3.0;
    reasons.push_back("the door did not open far enough: a longer arc");
  }
  if (has("grasp_force") || has("joint_torque") || has("torque_saturation")) {
    door_.translational_stiffness *= 0.7;
    reasons.push_back("the grasp force or a joint torque is too high: softer translation");
  }
  if (has("actuator_limits")) reasons.push_back(door_slower(evidence));
  if (reasons.empty()) reasons.push_back("a finding I have no specific rule for: I keep the design");
  plan_door();
  std::string text = "From the evidence: ";
  for (std::size_t i = 0; i < reasons.size(); ++i) text += (i ? "; " : "") + reasons[i];
  return text + ".\n\n" + block("metrics", door_metrics()) + block("task_controller", door_task_controller_block()) +
         block("tracking_controller", door_tracking_controller_block()) +
         block("tracking_converter", door_tracking_converter());
}

// actuator_limits refuted a run ("... (usage U)": a joint at U times its velocity limit): every joint's speed
// along the path scales with 1 / the arc's duration, so the budget the path is timed for shrinks by the excess
// (with a tenth to spare) and the duration grows up to what the run leaves; the latch's release and the radius
// error add a catch-up motion that the translational damping slows, so that grows by half (up to critical-ish
// 1 s, far inside the sampled-data bound of the arm's ~1 kg operational inertia at 1 kHz).
std::string BuiltinDesigner::door_slower(const std::string& evidence) {
  static const std::regex usage_re(R"(actuator_limits[^\n]*\(usage ([-+0-9.eE]+)\))");
  std::smatch m;
  double usage = 2.0;  // a refutation that does not say by how much: halve the speed
  if (std::regex_search(evidence, m, usage_re) && to_number(m.str(1)) > 1.0) usage = to_number(m.str(1));
  const double before = door_.open_time;
  door_.speed_budget = std::min(door_.speed_budget, door_.planned_usage) * 0.9 / usage;
  door_.damping_ratio = std::min(kMaxDampingRatio, door_.damping_ratio * 1.5);
  return "a joint ran at " + format_number(usage, 3) + " times its velocity limit: the arc timed for " +
         format_number(door_.speed_budget, 3) + " of the limits (its duration from " + num(before) +
         " s to as much as the run leaves), and the translational damping raised to " +
         num(door_.damping_ratio * door_.translational_stiffness) + " N s/m (slower catch-up after the latch)";
}

std::string BuiltinDesigner::door_summary(int dialogue) const {
  const DoorPlan& d = door_;
  switch (dialogue) {
    case 1:
      return "Strategy: CartesianInterpolationController on an arc of " + format_number(d.arc_deg, 4) +
             " deg about the hinge estimated at the middle of the stated radius range; CartesianStiffnessController "
             "on the arm model, translational stiffness " + num(d.translational_stiffness) +
             " N/m, a null-space posture spring towards a joint path planned away from the joint limits.";
    case 2:
      return "Converters: target_pose = task_pose, target_twist = task_twist, nullspace_posture = the planned joint "
             "path interpolated by task_progress; no task converter.";
    default:
      return "Final door design after " + std::to_string(d.parameter_rounds) + " retuning round(s): arc " +
             format_number(d.arc_deg, 4) + " deg over " + num(d.open_time) + " s (planned peak joint speed " +
             format_number(d.planned_usage, 2) + " of the limits), translational stiffness " +
             num(d.translational_stiffness) + " N/m, damping " +
             num(d.translational_stiffness * d.damping_ratio) + " N s/m.";
  }
}

}  // namespace mcv::synth
