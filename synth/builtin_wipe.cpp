// The builtin designer's wiping expertise (issue 11): from the opening's board, marks and wipe criterion lines
// (synth::task_in_words) and the start pose, a Cartesian path across the strip (CartesianInterpolationController)
// for the five pose axes and the desired wrench on the board's normal (PoseForceController, world z
// force-controlled): the force does not depend on where exactly the board is, which a position-controlled path
// gets wrong by the board's height error times the contact's stiffness. Gains: stiff rotation (the friction at the
// eraser's tip, eraser_offset below the end effector, tilts a soft wrist and the tip lags) within the sampled-data
// bound Kd T < 2, and the dynamically consistent null space (the velocity-weighted one lets the contact wrench,
// which the controller does not model, drive the self-motion: a slow instability that plant_stability refutes).

#include <cmath>
#include <regex>
#include <sstream>

#include "core/format.h"
#include "synth/answer_text.h"
#include "synth/builtin_designer.h"

namespace mcv::synth {
namespace {

using answer::block;
using answer::num;
using answer::number;
constexpr auto& vec = answer::list;

constexpr double kStartTime = 0.5;   // s of pressing before the path moves (the contact settles)
constexpr double kSpeed = 0.1;       // m/s, the path's mean speed
constexpr double kMinPathTime = 2.0; // s
constexpr double kEndTime = 1.5;     // s left at the end of the run

}  // namespace

void BuiltinDesigner::read_wipe(const std::string& opening) {
  static const std::regex scene_re(
      R"re(Scene: a wiping board, its top face at height ([-+0-9.eE]+) m,[^\n]*?a strip of marks [-+0-9.eE]+ m wide from \(([-+0-9.eE]+), ([-+0-9.eE]+)\) to \([-+0-9.eE]+, ([-+0-9.eE]+)\); the eraser's tip ([-+0-9.eE]+) m ahead)re");
  static const std::regex crit_re(
      R"re(Success criterion \(wipe\): the desired wrench \[0, 0, 0, 0, 0, -([-+0-9.eE]+)\] N;[^\n]*within the ([-+0-9.eE]+) s run)re");
  static const std::regex ee_re(R"(- measured_ee_pose: [^\n]*: \[([^\]]*)\])");
  std::smatch m, c, e;
  if (!std::regex_search(opening, m, scene_re) || !std::regex_search(opening, c, crit_re) ||
      !std::regex_search(opening, e, ee_re))
    return;
  WipePlan w;
  w.board_height = number(m.str(1));
  w.y_start = number(m.str(3));
  w.y_end = number(m.str(4));
  w.eraser_offset = number(m.str(5));
  w.force = number(c.str(1));
  w.duration = number(c.str(2));
  std::string pose = e.str(1);
  for (char& ch : pose)
    if (ch == ',') ch = ' ';
  std::istringstream in(pose);
  std::vector<double> v;
  for (double x; in >> x;) v.push_back(x);
  if (v.size() != 6 || !std::isfinite(w.force + w.duration + w.y_start + w.y_end)) return;
  w.start_pose = Eigen::Map<Eigen::VectorXd>(v.data(), 6);
  w.path_time = std::max(kMinPathTime, std::min(w.duration - kStartTime - kEndTime,
                                                std::abs(w.y_end - w.y_start) / kSpeed));
  w.seen = true;
  wipe_ = w;
}

std::string BuiltinDesigner::wipe_task_controller_block() const {
  Eigen::VectorXd end = wipe_.start_pose;
  end[4] += wipe_.y_end - wipe_.y_start;
  std::ostringstream o;
  o << "import numpy as np\n"
    << "# The end effector's path across the strip at its start orientation (the tip " << num(wipe_.eraser_offset)
    << " m below it), after " << num(kStartTime) << " s of pressing\n"
    << "task_controller = CartesianInterpolationController(\n"
    << "    waypoints=np.array([" << vec(wipe_.start_pose) << ",\n"
    << "                        " << vec(end) << "]),\n"
    << "    duration=" << num(wipe_.path_time) << ", start_time=" << num(kStartTime)
    << ", profile=\"minimum_jerk\")\n";
  return o.str();
}

std::string BuiltinDesigner::wipe_tracking_controller_block() const {
  return "import numpy as np\n"
         "# Hybrid pose/force control: world z (the board's normal) force-controlled, the other five axes follow\n"
         "# the path; stiff rotation against the tip's friction (Kd T = 0.28 and 0.1 at 1 kHz); the dynamically\n"
         "# consistent null space (the contact wrench must not drive the self-motion)\n"
         "tracking_controller = PoseForceController(tracking_model, force_control_axis_mask=[0, 0, 0, 0, 0, 1],\n"
         "    pose_stiffness=np.array([20000, 20000, 20000, 2500, 2500, 2500]),\n"
         "    pose_damping=np.array([280, 280, 280, 100, 100, 100]))\n";
}

std::string BuiltinDesigner::wipe_metrics() const {
  return "import numpy as np\n"
         "def normal_force(measured_ee_wrench):\n"
         "    return measured_ee_wrench[5]\n";
}

std::string BuiltinDesigner::wipe_strategy_answer() const {
  return "Wiping is an interaction task: what matters along the board's normal is the force, and a position-"
         "controlled path would press by the board's height error times the contact's stiffness. The task level "
         "is a Cartesian path across the strip, from the start pose along world y by " +
         num(wipe_.y_end - wipe_.y_start) + " m over " + num(wipe_.path_time) + " s (minimum jerk, after " +
         num(kStartTime) + " s of pressing). The tracking level is hybrid pose/force control on the arm model: "
         "world z force-controlled with the desired wrench [0, 0, 0, 0, 0, -" + num(wipe_.force) +
         "], the other five axes following the path, the rotation stiff so that the friction at the eraser's "
         "tip does not tilt the wrist.\n\n" +
         block("task_model", "task_model = setup_placeholder_model()\n") +
         block("tracking_model", "tracking_model = setup_arm_model(arm_type)\n") +
         block("task_controller", wipe_task_controller_block()) +
         block("tracking_controller", wipe_tracking_controller_block());
}

std::string BuiltinDesigner::wipe_data_flow_answer() const {
  std::ostringstream w;
  w << "import numpy as np\n"
    << "def target_pose(task_pose, controller_parameters):\n"
    << "    # the path's position at the start's exact orientation (the opening rounds the pose to 4 digits)\n"
    << "    pose = np.array(task_pose)\n"
    << "    pose[0:3] = controller_parameters[\"initial_ee_pose\"][0:3]\n"
    << "    return pose\n"
    << "\n"
    << "def target_twist(task_twist):\n"
    << "    return task_twist\n"
    << "\n"
    << "def wrench(task_progress):\n"
    << "    # the desired wrench (rotation first): pressing down on the board\n"
    << "    return np.array([0.0, 0.0, 0.0, 0.0, 0.0, -" << num(wipe_.force) << "])\n";
  return "The path's position and twist with the start's orientation are the pose axes' target; the wrench is the desired one, constant. The task "
         "controller reads the time itself (no task converter functions).\n\n" +
         block("task_converter", "import numpy as np\n# no functions: the path's clock is the measured time\n") +
         block("tracking_converter", w.str());
}

std::string BuiltinDesigner::wipe_parameters_answer(const std::vector<std::string>& failed) const {
  if (failed.empty())
    return "Every success check passed and the verifier raised no finding, so I keep the design and name the "
           "metrics to watch.\n\n" +
           block("metrics", wipe_metrics());
  return "A finding I have no specific rule for: I keep the design.\n\n" + block("metrics", wipe_metrics());
}

std::string BuiltinDesigner::wipe_summary(int dialogue) const {
  switch (dialogue) {
    case 1:
      return "Strategy: CartesianInterpolationController across the strip (" + num(wipe_.path_time) +
             " s), PoseForceController on the arm model with world z force-controlled at the desired wrench.";
    case 2:
      return "Converters: target_pose = task_pose at the start's orientation, target_twist = task_twist, wrench = [0, 0, 0, 0, 0, -" +
             num(wipe_.force) + "].";
    default:
      return "The design kept; metric: the normal force.";
  }
}

}  // namespace mcv::synth
