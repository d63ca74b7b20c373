#include "synth/builtin_designer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <regex>
#include <sstream>

#include "controllers/model_templates.h"
#include "core/error.h"
#include "core/format.h"
#include "core/version.h"
#include "exec/reference_designs.h"
#include "verify/lqr.h"
#include "synth/prompt.h"

namespace mcv::synth {
namespace {

std::string full(double x) { return format_number(x, 17); }
std::string short_num(double x) { return format_number(x); }

std::string block(const std::string& step, const std::string& code) {
  return "<" + step + ">\n```python\n" + code + "```\n";
}

// The fixed text a prompt starts with (before its first placeholder), trimmed.
std::string prompt_prefix(const std::string& name, const std::string& dir) {
  const PromptText p = load_prompt(name, dir.empty() ? default_prompts_dir() : dir);
  std::string s = p.text.substr(0, p.text.find("{{"));
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
  return s;
}

bool starts_with(const std::string& s, const std::string& prefix) {
  return !prefix.empty() && s.compare(0, prefix.size(), prefix) == 0;
}

}  // namespace

BuiltinDesigner::BuiltinDesigner(std::string prompts_dir) : prompts_dir_(std::move(prompts_dir)) {}

namespace {

// The first capture of `re` in `text` as a number, or `fallback`.
double number_after(const std::string& text, const std::regex& re, double fallback) {
  std::smatch m;
  if (!std::regex_search(text, m, re)) return fallback;
  try {
    return std::stod(m.str(1));
  } catch (const std::exception&) {
    return fallback;
  }
}

}  // namespace

void BuiltinDesigner::read_task(const std::string& opening) {
  // Everything comes from the opening's words (synth::task_in_words): the scene's attributes, the initial
  // state, the success criterion and the template queries' values.
  static const std::regex scene_re(
      R"re(Scene: a cart-pole: cart_mass ([^ ]+) kg, pole_mass ([^ ]+) kg \((a uniform rod|a point mass at the tip)\), pole_length ([^ ]+) m, pin_damping ([^ ]+) N m s/rad; pole joint "([^"]+)")re");
  std::smatch m;
  balance_ = std::regex_search(opening, m, scene_re);
  if (!balance_) return;
  cart_pole_.cart_mass = std::stod(m.str(1));
  cart_pole_.pole_mass = std::stod(m.str(2));
  cart_pole_.uniform_pole = m.str(3) == "a uniform rod";
  cart_pole_.pole_length = std::stod(m.str(4));
  cart_pole_.pin_damping = std::stod(m.str(5));
  pole_joint_ = m.str(6);
  arm_inertia_ = number_after(opening, std::regex(R"(arm_inertia_along\(\[0, 1, 0\]\) = ([-+0-9.eE]+) kg)"), 0.0);
  effective_cart_mass_ = cart_pole_.cart_mass + arm_inertia_;
  if (initialised_) return;
  initialised_ = true;
  // Bryson's rule: each weight is 1 / (the largest acceptable value)^2. The cart may travel a quarter of the
  // allowed deviation, the pole tilt as much as it starts with, the cart move at 0.3 m/s, the pole turn at 1 rad/s,
  // and the force reach 1 N.
  const double y_max =
      number_after(opening, std::regex(R"(its y within ([-+0-9.eE]+) m of the start over the run)"), 0.08) / 4.0;
  double theta0 = std::abs(number_after(opening, std::regex(", " + pole_joint_ + R"( = ([-+0-9.eE]+))"), 0.1));
  if (theta0 < 1e-3) theta0 = 0.1;
  weights_.q[0] = 1.0 / (y_max * y_max);
  weights_.q[1] = 1.0 / (theta0 * theta0);
  weights_.q[2] = 1.0 / (0.3 * 0.3);
  weights_.q[3] = 1.0;
  weights_.r = 1.0;
}

void BuiltinDesigner::cart_pole_model(Eigen::MatrixXd& A, Eigen::MatrixXd& B) const {
  const models::CartPoleSpec& cp = cart_pole_;
  const double M = effective_cart_mass_, m = cp.pole_mass, l = cp.pole_length, b = cp.pin_damping, g = 9.81;
  const double lc = cp.uniform_pole ? l / 2.0 : l;
  const double Ip = cp.uniform_pole ? m * l * l / 3.0 : m * l * l;
  const double D = (M + m) * Ip - (m * lc) * (m * lc);
  A = Eigen::MatrixXd::Zero(4, 4);
  A(0, 2) = 1.0;
  A(1, 3) = 1.0;
  A(2, 1) = m * lc * m * g * lc / D;
  A(2, 3) = -m * lc * b / D;
  A(3, 1) = (M + m) * m * g * lc / D;
  A(3, 3) = -(M + m) * b / D;
  B = Eigen::MatrixXd::Zero(4, 1);
  B(2, 0) = Ip / D;
  B(3, 0) = m * lc / D;
}

std::string BuiltinDesigner::wrench_converter() const {
  Eigen::MatrixXd A, B;
  cart_pole_model(A, B);
  const Eigen::Vector4d q(weights_.q[0], weights_.q[1], weights_.q[2], weights_.q[3]);
  const verify::LqrResult lqr =
      verify::lqr_continuous(A, B, Eigen::MatrixXd(q.asDiagonal()), Eigen::MatrixXd::Constant(1, 1, weights_.r));
  const std::string pole = pole_joint_;
  std::ostringstream o;
  o << "import numpy as np\n"
    << "def target_pose(controller_parameters):\n"
    << "    return controller_parameters[\"initial_ee_pose\"]\n"
    << "\n"
    << "def wrench(measured_ee_pose, measured_ee_twist, measured_joint_states, controller_parameters):\n"
    << "    # LQR gain computed offline on the cart-pole linearized about the upright pole (M = "
    << short_num(effective_cart_mass_) << " kg), Q = diag(" << short_num(weights_.q[0]) << ", "
    << short_num(weights_.q[1]) << ", " << short_num(weights_.q[2]) << ", " << short_num(weights_.q[3])
    << "), R = " << short_num(weights_.r) << "\n"
    << "    K = np.array([" << full(lqr.K(0, 0)) << ", " << full(lqr.K(0, 1)) << ", " << full(lqr.K(0, 2)) << ", "
    << full(lqr.K(0, 3)) << "])\n"
    << "    pole = measured_joint_states[\"" << pole << "\"]\n"
    << "    z = np.array([measured_ee_pose[4] - controller_parameters[\"initial_ee_pose\"][4], pole[\"positions\"][0],\n"
    << "                  measured_ee_twist[4], pole[\"velocities\"][0]])\n"
    << "    w = np.zeros(6)\n"
    << "    w[4] = -np.dot(K, z)\n"
    << "    return w\n";
  return o.str();
}

std::string BuiltinDesigner::joint_pd_converter() const {
  return "import numpy as np\n"
         "def tau(measured_arm_position, measured_arm_velocity, controller_parameters):\n"
         "    # joint PD about the start configuration; no gravity compensation is possible without a robot model\n"
         "    kp = np.array([200.0, 200.0, 200.0, 200.0, 50.0, 50.0, 50.0])\n"
         "    kd = np.array([20.0, 20.0, 20.0, 20.0, 0.3, 0.3, 0.3])\n"
         "    q0 = controller_parameters[\"initial_arm_position\"]\n"
         "    return kp * (q0 - measured_arm_position) - kd * measured_arm_velocity\n";
}

std::string BuiltinDesigner::describe() const {
  return std::string("builtin: rule-based offline designer of mcverify ") + kVersion + " (no LLM)";
}

std::string BuiltinDesigner::controller_block() const {
  std::ostringstream o;
  o << "import numpy as np\n"
    << "# Bryson-rule weights of [y, theta, y', theta'] and of the cart force\n"
    << "Q = np.diag([" << short_num(weights_.q[0]) << ", " << short_num(weights_.q[1]) << ", "
    << short_num(weights_.q[2]) << ", " << short_num(weights_.q[3]) << "])\n"
    << "R = np.array([[" << short_num(weights_.r) << "]])\n"
    << "task_controller = LQRController(task_model, Q, R)\n";
  return o.str();
}

std::string BuiltinDesigner::strategy_answer() const {
  if (!balance_) {
    return "I have no skill-specific rule for this task (its scene has no cart-pole), so I hold the end effector "
           "at its start pose: no task controller, and a pose/force controller with every axis under pose "
           "control.\n\n" +
           block("task_model", "task_model = setup_placeholder_model()\n") +
           block("tracking_model", "tracking_model = setup_arm_with_objects_model(arm_type, object_info)\n") +
           block("task_controller", "task_controller = None\n") +
           block("tracking_controller",
                 "tracking_controller = PoseForceController(tracking_model, force_control_axis_mask=[0, 0, 0, 0, 0, 0])\n");
  }
  if (mode_ == "template")
    return "Without a task level, the pose/force controller carries the whole design: it applies a force along world "
           "y that I compute in its wrench converter by an LQR law designed offline on the linearized cart-pole "
           "(cart plus the arm's inertia along y), and holds the other five axes at the start pose.\n\n" +
           block("tracking_model", "tracking_model = setup_arm_with_objects_model(arm_type, object_info)\n") +
           block("tracking_controller",
                 "tracking_controller = PoseForceController(tracking_model, force_control_axis_mask=[0, 0, 0, 0, 1, 0])\n");
  const models::CartPoleSpec& cp = cart_pole_;
  const double m = cp.pole_mass, l = cp.pole_length;
  const double lc = cp.uniform_pole ? l / 2.0 : l;
  const double Ip = cp.uniform_pole ? m * l * l / 3.0 : m * l * l;
  std::ostringstream tm;
  tm << "import numpy as np\n"
     << "# Cart-pole linearized about the upright pole. z = [y, theta, y', theta'], v = force on the cart along y.\n"
     << "# M: the cart's mass + the arm's inertia along world y at the start pose (the cart is welded to the arm)\n"
     << "M = " << short_num(cp.cart_mass) << " + arm_inertia_along([0, 1, 0])\n"
     << "m = " << full(m) << "  # pole mass, kg\n"
     << "lc = " << full(lc) << "  # pin to the pole's centre of mass, m\n"
     << "Ip = " << full(Ip) << "  # pole inertia about the pin, kg m^2\n"
     << "b = " << full(cp.pin_damping) << "  # pin damping, N m s/rad\n"
     << "g = 9.81\n"
     << "# (M + m) y'' - m lc theta'' = F;  -m lc y'' + Ip theta'' = m g lc theta - b theta'\n"
     << "D = (M + m) * Ip - (m * lc) ** 2\n"
     << "A = np.array([[0, 0, 1, 0],\n"
     << "              [0, 0, 0, 1],\n"
     << "              [0, m * lc * m * g * lc / D, 0, -m * lc * b / D],\n"
     << "              [0, (M + m) * m * g * lc / D, 0, -(M + m) * b / D]])\n"
     << "B = np.array([[0], [0], [Ip / D], [m * lc / D]])\n"
     << "task_model = setup_linear_model(np.zeros(4), np.zeros(1), A, B,\n"
     << "                                state_names=\"y (m), theta (rad), y' (m/s), theta' (rad/s)\",\n"
     << "                                input_names=\"F (N)\")\n";
  return "The pole on the cart is an inverted pendulum: its task state is the cart position and the pole angle with "
         "their rates, and the one task control is the force pushing the cart along world y. The cart is welded to "
         "the end effector, so the force also accelerates the arm: the task model's cart mass is the cart's own "
         "plus the arm's operational-space inertia along y (" +
         short_num(arm_inertia_) +
         " kg at the start pose). An LQR on this linear model balances the pole; a pose/force controller on the "
         "arm applies the LQR force along y and holds the other five axes of the end effector at the start pose "
         "(gravity of the arm, the cart and the pole compensated by the arm-with-objects model).\n\n" +
         block("task_model", tm.str()) +
         block("tracking_model", "tracking_model = setup_arm_with_objects_model(arm_type, object_info)\n") +
         block("task_controller", controller_block()) +
         block("tracking_controller",
               "tracking_controller = PoseForceController(tracking_model, force_control_axis_mask=[0, 0, 0, 0, 1, 0])\n");
}

std::string BuiltinDesigner::data_flow_answer() const {
  if (mode_ == "api" || mode_ == "hierarchy")
    return "Without templates there is no robot model in the code: no gravity compensation, no Jacobian to turn a "
           "cart force into joint torques. I have no rule that balances the pole under these restrictions; the best "
           "I can write is a joint PD that holds the start configuration (wrist damping kept below the 1 kHz "
           "sampled-data limit).\n\n" +
           block("tracking_converter", joint_pd_converter());
  if (mode_ == "template" && balance_)
    return "The wrench converter computes the task state from the end-effector pose and twist and the pole joint, "
           "and applies the LQR law along y; the pose target is the start pose.\n\n" +
           block("tracking_converter", wrench_converter());
  if (!balance_) {
    return "The pose target is the start pose; no force is commanded.\n\n" +
           block("tracking_converter",
                 "import numpy as np\n"
                 "def target_pose(controller_parameters):\n"
                 "    return controller_parameters[\"initial_ee_pose\"]\n"
                 "\n"
                 "def wrench(controller_parameters):\n"
                 "    return np.zeros(6)\n");
  }
  const std::string pole = pole_joint_;
  return "The task state comes from the end effector's y position (index 4 of the pose, rotation first) relative "
         "to its start, the pole joint's angle, and their rates (index 4 of the twist). The tracking controller "
         "holds the start pose and receives the LQR force as the y component of the wrench.\n\n" +
         block("task_converter",
               "import numpy as np\n"
               "def x(measured_ee_pose, measured_ee_twist, measured_joint_states, controller_parameters):\n"
               "    y0 = controller_parameters[\"initial_ee_pose\"][4]\n"
               "    pole = measured_joint_states[\"" + pole + "\"]\n"
               "    return np.array([measured_ee_pose[4] - y0, pole[\"positions\"][0], measured_ee_twist[4],\n"
               "                     pole[\"velocities\"][0]])\n") +
         block("tracking_converter",
               "import numpy as np\n"
               "def target_pose(controller_parameters):\n"
               "    return controller_parameters[\"initial_ee_pose\"]\n"
               "\n"
               "def wrench(task_u):\n"
               "    w = np.zeros(6)\n"
               "    w[4] = task_u[0]\n"
               "    return w\n");
}

std::string BuiltinDesigner::parameters_answer(const std::string& evidence) {
  ++parameter_turns_;
  const std::string metrics =
      balance_ ? "import numpy as np\n"
                 "def pole_angle(measured_joint_states):\n"
                 "    return measured_joint_states[\"" + pole_joint_ + "\"][\"positions\"][0]\n"
                 "\n"
                 "def cart_displacement(measured_ee_pose, controller_parameters):\n"
                 "    return measured_ee_pose[4] - controller_parameters[\"initial_ee_pose\"][4]\n"
                 "\n"
                 "def cart_force(measured_ee_wrench):\n"
                 "    return measured_ee_wrench[4]\n"
               : "import numpy as np\n"
                 "def ee_displacement(measured_ee_pose, controller_parameters):\n"
                 "    return np.linalg.norm(measured_ee_pose[3:6] - controller_parameters[\"initial_ee_pose\"][3:6])\n";
  // What failed: success checks ("- name: FAILED (...)") and findings ("- obligation: refuted: ...").
  std::vector<std::string> failed;
  // A refuted task_success names the success check its counterexample run failed ("the success check NAME").
  const std::regex check_re(R"(^- ([A-Za-z_]+): (FAILED|refuted|inconclusive))");
  const std::regex sampled_check_re(R"(the success check ([A-Za-z_]+))");
  std::istringstream in(evidence);
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (std::regex_search(line, m, check_re)) failed.push_back(m.str(1));
    if (std::regex_search(line, m, sampled_check_re)) failed.push_back(m.str(1));
  }
  auto has = [&](const std::string& n) { return std::find(failed.begin(), failed.end(), n) != failed.end(); };
  if (failed.empty() || !balance_ || mode_ == "api" || mode_ == "hierarchy") {
    std::string why = failed.empty() ? "Every success check passed and the verifier raised no finding, so I keep "
                                       "the gains and only name the metrics to watch."
                                     : "I have no tuning rule for this task in this mode; I keep the design.";
    return why + "\n\n" + block("metrics", metrics);
  }
  std::vector<std::string> reasons;
  const Weights before = weights_;
  if (has("ee_y_travel") || has("ee_y_final")) {
    weights_.q[0] *= 4.0;
    weights_.q[2] *= 2.0;
    reasons.push_back("the cart travels too far or does not come back: heavier weights on y and y'");
  }
  if (has("pole_settled")) {
    weights_.q[1] *= 4.0;
    reasons.push_back("the pole does not settle in time: heavier weight on the angle");
  }
  if (has("ee_x") || has("ee_z") || has("ee_orientation") || has("plant_stability") || has("run_completed") ||
      has("task_convergence")) {
    weights_.r *= 4.0;
    reasons.push_back("the arm is pushed too hard (pose disturbed, unstable or diverging): a heavier force weight R");
  }
  if (has("model_fidelity"))
    reasons.push_back("the model fidelity finding would mean the task model is wrong; mine is derived from the "
                      "physics and the plant's inertia, so I keep it and soften the gains instead");
  if (has("model_fidelity") && before.r == weights_.r) weights_.r *= 4.0;
  if (reasons.empty()) {
    weights_.r *= 2.0;
    reasons.push_back("a finding I have no specific rule for: gentler gains");
  }
  std::string text = "From the evidence: ";
  for (std::size_t i = 0; i < reasons.size(); ++i) text += (i ? "; " : "") + reasons[i];
  text += ".\n\n";
  if (mode_ == "template") return text + block("metrics", metrics) + block("tracking_converter", wrench_converter());
  return text + block("metrics", metrics) + block("task_controller", controller_block());
}

std::string BuiltinDesigner::summary_answer(int dialogue) const {
  std::ostringstream o;
  if (!balance_) return "The design holds the end effector at its start pose; no skill-specific control.";
  switch (dialogue) {
    case 1:
      o << "Strategy: task state z = [y, theta, y', theta'] (cart position along world y from its start, PolePin "
           "angle, rates), task control the force on the cart along y. Task model: the cart-pole linearized about "
           "the upright pole with effective cart mass M = "
        << short_num(effective_cart_mass_)
        << " kg (cart plus the arm's inertia along y). Task controller: LQRController. Tracking: "
           "PoseForceController on the arm-with-objects model, force control along world y only.";
      break;
    case 2:
      o << "Converters: x = [ee y - start y, PolePin angle, ee y velocity, PolePin rate]; target_pose = the start "
           "pose; wrench = [0, 0, 0, 0, u, 0].";
      break;
    default:
      o << "Final weights: Q = diag(" << short_num(weights_.q[0]) << ", " << short_num(weights_.q[1]) << ", "
        << short_num(weights_.q[2]) << ", " << short_num(weights_.q[3]) << "), R = " << short_num(weights_.r)
        << ", after " << parameter_turns_ << " parameter turn(s).";
  }
  return o.str();
}

std::string BuiltinDesigner::complete(const std::vector<Message>& messages) {
  require(messages.size() >= 2, "builtin designer: expected a system message and a user message");
  const std::string& opening = messages[1].content;
  read_task(opening);
  {
    const std::string& system = messages[0].content;
    const std::string key = "Prompt mode: ";
    const std::size_t at = system.find(key);
    mode_ = "full";
    if (at != std::string::npos) {
      std::size_t end = at + key.size();
      while (end < system.size() && std::isalpha(static_cast<unsigned char>(system[end]))) ++end;
      mode_ = system.substr(at + key.size(), end - at - key.size());
    }
  }
  int dialogue = 0;
  if (opening.find("Dialogue 1 of 3") != std::string::npos) dialogue = 1;
  if (opening.find("Dialogue 2 of 3") != std::string::npos) dialogue = 2;
  if (opening.find("Dialogue 3 of 3") != std::string::npos) dialogue = 3;
  if (dialogue == 0)
    throw ServiceError("builtin designer: the conversation is not one of the three dialogues (no \"Dialogue k of 3\" "
                       "heading in its first user message)");
  const std::string& last = messages.back().content;
  static const char* kSummaries[] = {"strategy_summary", "data_flow_summary", "parameters_summary"};
  if (messages.size() > 2 && starts_with(last, prompt_prefix(kSummaries[dialogue - 1], prompts_dir_)))
    return summary_answer(dialogue);
  switch (dialogue) {
    case 1: return strategy_answer();
    case 2: return data_flow_answer();
    default: return parameters_answer(last);
  }
}

}  // namespace mcv::synth
