// The builtin designer's safe pick-and-place expertise (issue 10), from the conversation alone: the opening's
// pick-and-place scene sentences (the gripper frame's tool offset, its pick and place poses, the grasp sensor's
// rule) and the pick_and_place criterion (d_min) as synth/task_words.cpp writes them. Full mode only.
//
// Strategy (the original study's):
//   task controller   KinematicTrajectoryModelPredictiveController on the arm with the scene's obstacles:
//                     joint-space waypoints for the gripper frame (tool_offset) around every obstacle at d_min plus
//                     a margin at the knots, resolve_period 3.0 s, num_steps 20 (as in the original);
//   tracking          SafeController (the safe set algorithm on the joint torques around a joint PD with gravity
//                     compensation) at the same d_min: it keeps the path between the knots clear, which the plan
//                     alone does not;
//   sequencing        the task converter aims the MPC at the pick pose until the grasp sensor says the cube is held
//                     (measured_grasp["held"]), then at the place pose (also once it is placed); the carrying flag
//                     of both controllers is the sensor's held signal, so that the cube joins the arm's collision
//                     geometry exactly while it is carried.
// Parameter rounds: a clearance finding (collision_free, the clearance check) doubles the MPC's knot margin;
// a pick or place not reached raises the terminal weight four-fold; an actuator_limits finding slows the plan
// (velocity_fraction times 0.9 / the usage the finding names). Otherwise it keeps the design and names the metrics.

#include <algorithm>
#include <regex>
#include <sstream>

#include "core/format.h"
#include "synth/answer_text.h"
#include "synth/builtin_designer.h"

namespace mcv::synth {

struct BuiltinDesigner::PickPlacePlan {
  Eigen::VectorXd tool_offset, pick, place;  // m; [roll, pitch, yaw, x, y, z] of the gripper frame
  double min_distance = 0.03;                // m, d_min
  // The MPC's tunables (template defaults, as in the original study, until a parameter round changes them).
  double resolve_period = 3.0, margin = 0.01, velocity_fraction = 0.5, terminal_weight = 100.0;
  int num_steps = 20;
  int rounds = 0;
};

namespace {

using answer::block;
using answer::num;

std::string vec(const Eigen::VectorXd& v) {
  std::string s = "np.array([";
  for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? ", " : "") + num(v[i]);
  return s + "])";
}

using answer::numbers;

// The failed success checks and refuted or inconclusive obligations the parameter prompt shows.
std::vector<std::string> failures(const std::string& evidence) {
  static const std::regex check_re(R"(^- ([A-Za-z_]+): (FAILED|refuted|inconclusive))");
  static const std::regex sampled_re(R"(the success check ([A-Za-z_]+))");
  std::vector<std::string> out;
  std::istringstream in(evidence);
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (std::regex_search(line, m, check_re)) out.push_back(m.str(1));
    if (std::regex_search(line, m, sampled_re)) out.push_back(m.str(1));
  }
  return out;
}

}  // namespace

void BuiltinDesigner::read_pick_place(const std::string& opening) {
  static const std::regex scene_re(R"(Scene: pick and place: )");
  static const std::regex tool_re(R"(tool_offset \[([^\]]*)\] m on the end-effector frame)");
  static const std::regex pick_re(R"(pick pose \[roll, pitch, yaw, x, y, z\] = \[([^\]]*)\])");
  static const std::regex place_re(R"(its place pose = \[([^\]]*)\])");
  static const std::regex dmin_re(R"(Success criterion \(pick_and_place\):[^\n]*d_min = ([-+0-9.eE]+) m)");
  std::smatch s, t, p, q, d;
  if (!std::regex_search(opening, s, scene_re) || !std::regex_search(opening, t, tool_re) ||
      !std::regex_search(opening, p, pick_re) || !std::regex_search(opening, q, place_re) ||
      !std::regex_search(opening, d, dmin_re))
    return;
  PickPlacePlan plan = pick_place_ ? *pick_place_ : PickPlacePlan();  // later openings keep the tuning
  plan.tool_offset = numbers(t.str(1));
  plan.pick = numbers(p.str(1));
  plan.place = numbers(q.str(1));
  const Eigen::VectorXd dmin = numbers(d.str(1));
  if (plan.tool_offset.size() != 3 || plan.pick.size() != 6 || plan.place.size() != 6 || dmin.size() != 1 ||
      !plan.pick.allFinite() || !plan.place.allFinite() || !(dmin[0] >= 0.0))
    return;
  plan.min_distance = dmin[0];
  pick_place_ = std::make_shared<PickPlacePlan>(plan);
}

std::string BuiltinDesigner::pick_place_answer(int dialogue, const std::string& last, bool summary) {
  const PickPlacePlan& p = *pick_place_;
  auto mpc_code = [](const PickPlacePlan& q) {
    return "import numpy as np\n"
           "# Joint-space waypoints for the gripper frame around the obstacles, d_min plus a margin at the knots\n"
           "task_controller = KinematicTrajectoryModelPredictiveController(tracking_model, tool_offset=" +
           vec(q.tool_offset) + ",\n    resolve_period=" + num(q.resolve_period) + ", num_steps=" +
           std::to_string(q.num_steps) + ", min_distance=" + num(q.min_distance) + ", margin=" + num(q.margin) +
           ",\n    velocity_fraction=" + num(q.velocity_fraction) + ", terminal_weight=" + num(q.terminal_weight) +
           ")\n";
  };
  const std::string mpc = mpc_code(p);
  const std::string safe =
      "# The safe set algorithm keeps every link (and the held cube) clear between the knots as well\n"
      "tracking_controller = SafeController(tracking_model, min_distance=" + num(p.min_distance) + ")\n";
  const std::string metrics =
      "import numpy as np\n"
      "def cube_held(measured_grasp):\n"
      "    return measured_grasp[\"held\"]\n"
      "\n"
      "def cube_placed(measured_grasp):\n"
      "    return measured_grasp[\"placed\"]\n"
      "\n"
      "def ee_height(measured_ee_pose):\n"
      "    return measured_ee_pose[5]\n";
  if (summary) {
    if (dialogue == 1)
      return "Strategy: KinematicTrajectoryModelPredictiveController (resolve_period " + num(p.resolve_period) +
             " s, " + std::to_string(p.num_steps) + " knots, d_min " + num(p.min_distance) + " m + margin " +
             num(p.margin) + " m) on the arm with the scene's obstacles; SafeController tracking it at d_min.";
    if (dialogue == 2)
      return "Converters: target_pose = the pick pose until measured_grasp says the cube is held, then the place "
             "pose; carrying = measured_grasp[\"held\"] for both controllers; q_desired, qdot_desired = the plan's.";
    return "Final pick-and-place design after " + std::to_string(p.rounds) + " retuning round(s): MPC margin " +
           num(p.margin) + " m, terminal weight " + num(p.terminal_weight) + ", velocity fraction " +
           num(p.velocity_fraction) + ".";
  }
  if (dialogue == 1)
    return "Picking and placing among obstacles with every link clear in continuous time: the task level plans "
           "joint-space waypoints of the gripper frame (tool_offset " + vec(p.tool_offset) + " m) towards the "
           "current goal pose around every obstacle, with d_min = " + num(p.min_distance) + " m plus a margin of " +
           num(p.margin) + " m at the knots, re-planned every " + num(p.resolve_period) + " s over " +
           std::to_string(p.num_steps) + " knots (the original study's settings). The straight path between two "
           "clear knots can still cut a corner of an obstacle, so the tracking level is the SafeController: a "
           "joint PD with gravity compensation towards the plan, its torque projected onto the safe set of every "
           "capsule-obstacle pair at the same d_min. Both controllers need the arm with the scene's obstacles.\n\n" +
           block("task_model", "task_model = setup_placeholder_model()\n") +
           block("tracking_model", "tracking_model = setup_arm_with_objects_model(arm_type, object_info)\n") +
           block("task_controller", mpc) + block("tracking_controller", safe);
  if (dialogue == 2)
    return "The grasp sensor sequences the task: the MPC aims at the pick pose until measured_grasp says the cube "
           "is held, then (and after it is placed) at the place pose; both controllers count the cube as part of "
           "the arm exactly while it is held. The SafeController tracks the plan's joint positions and "
           "velocities.\n\n" +
           block("task_converter",
                 "import numpy as np\n"
                 "def target_pose(measured_grasp):\n"
                 "    if measured_grasp[\"held\"] > 0.5 or measured_grasp[\"placed\"] > 0.5:\n"
                 "        return " + vec(p.place) + "\n"
                 "    return " + vec(p.pick) + "\n"
                 "\n"
                 "def carrying(measured_grasp):\n"
                 "    return np.array([measured_grasp[\"held\"]])\n") +
           block("tracking_converter",
                 "import numpy as np\n"
                 "def q_desired(task_q_desired):\n"
                 "    return task_q_desired\n"
                 "\n"
                 "def qdot_desired(task_qdot_desired):\n"
                 "    return task_qdot_desired\n"
                 "\n"
                 "def carrying(measured_grasp):\n"
                 "    return np.array([measured_grasp[\"held\"]])\n");
  const std::vector<std::string> failed = failures(last);
  auto has = [&](const char* n) { return std::find(failed.begin(), failed.end(), n) != failed.end(); };
  if (failed.empty())
    return "Every success check passed and the verifier raised no finding, so I keep the design and name the "
           "metrics to watch.\n\n" +
           block("metrics", metrics);
  PickPlacePlan& q = *pick_place_;
  ++q.rounds;
  std::vector<std::string> reasons;
  if (has("collision_free") || has("clearance")) {
    q.margin *= 2.0;
    reasons.push_back("a link came closer than d_min: the knots keep a margin of " + num(q.margin) + " m");
  }
  if (has("picked") || has("placed")) {
    q.terminal_weight *= 4.0;
    reasons.push_back("the gripper did not settle at a goal pose: a terminal weight of " + num(q.terminal_weight));
  }
  if (has("actuator_limits")) {
    // "... (usage U)": a joint at U times its limit; the joints' speeds scale with the plan's (measured: the peak
    // usage stays ~4.2 times the plan's velocity fraction, the safe filter's braking included), so the fraction
    // shrinks by the excess with a tenth to spare.
    static const std::regex usage_re(R"(actuator_limits[^\n]*\(usage ([-+0-9.eE]+)\))");
    std::smatch m;
    double usage = 2.0;  // a refutation that does not say by how much: half the speed
    if (std::regex_search(last, m, usage_re)) usage = std::max(1.0, std::stod(m.str(1)));
    q.velocity_fraction *= 0.9 / usage;
    reasons.push_back("a joint ran at " + format_number(usage, 4) + " times its velocity limit: the plan at " +
                      num(q.velocity_fraction) + " of the velocity limits");
  }
  if (reasons.empty()) {
    reasons.push_back("a finding I have no specific rule for: I keep the design");
    return "From the evidence: " + reasons[0] + ".\n\n" + block("metrics", metrics);
  }
  std::string text = "From the evidence: ";
  for (std::size_t i = 0; i < reasons.size(); ++i) text += (i ? "; " : "") + reasons[i];
  return text + ".\n\n" + block("metrics", metrics) + block("task_controller", mpc_code(q));
}

}  // namespace mcv::synth
