#include "synth/builtin_designer.h"
#include "synth/answer_text.h"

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
#include "synth/start_chain.h"

namespace mcv::synth {
namespace {

std::string full(double x) { return format_number(x, 17); }
std::string short_num(double x) { return format_number(x); }

using answer::block;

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

constexpr auto& parse_vector = answer::numbers;  // the numbers of "[a, b, c]" (inside the brackets)

// Rotation of a [roll, pitch, yaw, x, y, z] pose: R = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Matrix3d rotation_of(const Eigen::VectorXd& pose) {
  return (Eigen::AngleAxisd(pose[2], Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pose[1], Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(pose[0], Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

std::string vector_literal(const Eigen::VectorXd& v) {
  std::string s = "np.array([";
  for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? ", " : "") + format_number(v[i], 9);
  return s + "])";
}

std::string matrix_literal(const Eigen::MatrixXd& m, const std::string& indent) {
  std::string s = "np.array([";
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    s += i ? ",\n" + indent + "          [" : "[";
    for (Eigen::Index j = 0; j < m.cols(); ++j) s += (j ? ", " : "") + format_number(m(i, j), 7);
    s += "]";
  }
  return s + "])";
}

// M with its stiffness along d removed: M - M d d' M / (d' M d), symmetric and zero along d, unchanged on the
// directions M-orthogonal to d.
Eigen::MatrixXd free_along(const Eigen::MatrixXd& M, const Eigen::VectorXd& d) {
  const Eigen::VectorXd Md = M * d;
  return M - Md * Md.transpose() / d.dot(Md);
}


// The reflection rule for an actuator_limits finding (the pose/force balance law): the catch is what moves the
// joints fast.
constexpr const char* kJointLimitsRule =
    "a joint runs past its velocity or position limit while the cart moves: gentler pushes, the force weight R doubled";

}  // namespace

std::vector<std::pair<std::string, double>> stated_velocity_limits(const std::string& opening) {
  static const std::regex list_re(R"(speed stays within its velocity limit \(([^)]*) rad/s\))");
  static const std::regex item_re(R"((\S+) ([-+0-9.eE]+))");
  std::vector<std::pair<std::string, double>> out;
  std::smatch m;
  if (!std::regex_search(opening, m, list_re)) return out;
  const std::string list = m.str(1);
  for (auto it = std::sregex_iterator(list.begin(), list.end(), item_re); it != std::sregex_iterator(); ++it)
    out.emplace_back((*it).str(1), std::stod((*it).str(2)));
  return out;
}

void BuiltinDesigner::read_arm(const std::string& opening) {
  // From the data-flow opening's measurement list: the start configuration and every body's pose at the start.
  static const std::regex q0_re(R"(initial_arm_position: vector \(\d+\) \[([^\]]*)\])");
  static const std::regex ee_re(R"(- measured_ee_pose: [^\n]*: \[([^\]]*)\])");
  std::smatch m;
  if (!std::regex_search(opening, m, q0_re)) return;
  const Eigen::VectorXd q0 = parse_vector(m.str(1));
  if (!std::regex_search(opening, m, ee_re)) return;
  const Eigen::VectorXd ee = parse_vector(m.str(1));
  if (ee.size() != 6 || q0.size() == 0) return;
  // The joints' axes at the start, as the opening lists them (in the order of the arm position).
  static const std::regex joint_re(R"(\n +\S+: (?:revolute|continuous), axis \[([^\]]*)\] through \[([^\]]*)\], moves body \S+)");
  StartChain start;
  start.R_ee = rotation_of(ee);
  start.p_ee = ee.tail<3>();
  Eigen::MatrixXd J(6, q0.size());
  for (auto it = std::sregex_iterator(opening.begin(), opening.end(), joint_re); it != std::sregex_iterator(); ++it) {
    const Eigen::VectorXd axis = parse_vector((*it).str(1)), point = parse_vector((*it).str(2));
    if (axis.size() != 3 || point.size() != 3 || start.axis.size() >= static_cast<std::size_t>(q0.size())) return;
    const Eigen::Vector3d z = axis.normalized();
    J.col(static_cast<Eigen::Index>(start.axis.size())) << z, z.cross(Eigen::Vector3d(ee.tail<3>() - point));
    start.axis.push_back(z);
    start.point.push_back(point);
  }
  if (start.axis.size() != static_cast<std::size_t>(q0.size())) return;
  chain_ = start;
  chain_.names.clear();
  static const std::regex name_re(R"(\n +(\S+): (?:revolute|continuous), axis \[)");
  for (auto it = std::sregex_iterator(opening.begin(), opening.end(), name_re); it != std::sregex_iterator(); ++it)
    chain_.names.push_back((*it).str(1));
  chain_.q0 = q0;
  joint_.q0 = q0;
  joint_.J = J;
  // The least-norm joint motion that moves the end effector along world y only: d = W^-1 J' (J W^-1 J')^-1 e_y,
  // W^-1 the stated velocity limits squared (the identity when none are stated), so that no joint reaches its
  // limit long before the others.
  const std::vector<std::pair<std::string, double>> limits = stated_velocity_limits(opening);
  joint_.metric = Eigen::VectorXd::Ones(q0.size());
  if (limits.size() == static_cast<std::size_t>(q0.size()))
    for (Eigen::Index i = 0; i < q0.size(); ++i) {
      const double v = limits[static_cast<std::size_t>(i)].second;
      joint_.metric[i] = v * v;
    }
  Eigen::VectorXd ey = Eigen::VectorXd::Zero(6);
  ey[4] = 1.0;
  const Eigen::MatrixXd WJt = joint_.metric.asDiagonal() * J.transpose();
  joint_.d = WJt * (J * WJt).ldlt().solve(ey);
  joint_.c = J.row(4).transpose();
  // The straight joint path q0 + d s leaves the straight line of the end effector at second order; the
  // chain's kinematics (from the same body poses) gives the bend a: q(s) = q0 + d s + a s^2 along y.
  const double h = 0.04;  // m, about the cart's travel
  joint_.a = (start.along_y(h, joint_.metric) + start.along_y(-h, joint_.metric)) / (2.0 * h * h);
  // The joint PD gains of the start configuration's hold: stiff (the arm must follow the cart's path d
  // closely while the cart swings at a few hertz, and nothing else holds the pose), the damping low enough
  // for the 1 kHz sampling of the small inertias (the wrist's, and the upper arm's between the nearly
  // parallel base and upper-arm axes).
  Eigen::VectorXd kp = Eigen::VectorXd::Constant(q0.size(), 1000.0), kd = Eigen::VectorXd::Constant(q0.size(), 10.0);
  for (Eigen::Index i = 4; i < q0.size(); ++i) {
    kp[i] = 100.0;
    kd[i] = 0.3;
  }
  joint_.kd = kd;
  joint_.S = free_along(kp.asDiagonal(), joint_.d);
  joint_.D = free_along(kd.asDiagonal(), joint_.d);
  joint_.g = Eigen::VectorXd::Zero(q0.size());
  joint_.ok = true;
}

Eigen::RowVector4d BuiltinDesigner::lqr_gain() const {
  Eigen::MatrixXd A, B;
  cart_pole_model(A, B);
  const Eigen::Vector4d q(weights_.q[0], weights_.q[1], weights_.q[2], weights_.q[3]);
  const verify::LqrResult lqr =
      verify::lqr_continuous(A, B, Eigen::MatrixXd(q.asDiagonal()), Eigen::MatrixXd::Constant(1, 1, weights_.r));
  return lqr.K.row(0);
}

std::string BuiltinDesigner::joint_law_converter() const {
  const std::string in = "    ";
  std::ostringstream o;
  const Eigen::RowVector4d K = lqr_gain();
  const std::string pole = pole_joint_;
  const bool hierarchy = mode_ == "hierarchy";
  o << "import numpy as np\n";
  if (hierarchy)
    o << "def tau(measured_ee_pose, measured_ee_twist, measured_arm_position, measured_arm_velocity,\n"
      << "        measured_joint_states, controller_parameters):\n";
  else
    o << "def tau(measured_arm_position, measured_arm_velocity, measured_joint_states, controller_parameters):\n";
  o << in << "# Constants computed offline from the start pose (the joints' axes at the start, as the measurement\n"
    << in << "# list gives them). c: the start Jacobian's y row (dy = c . dq, and c F the joint torques of a force F\n"
    << in << "# along y); the cart's joint path d = W^-1 J' (J W^-1 J')^-1 e_y (c . d = 1), W^-1 = diag(velocity\n"
    << in << "# limits^2) when the task states them, else the identity\n"
    << in << "c = " << vector_literal(joint_.c) << "\n"
    << in << "# LQR gain of the cart-pole linearized about the upright pole, z = [y, theta, y', theta'],\n"
    << in << "# M = " << short_num(effective_cart_mass_) << " kg (cart + arm_inertia_along([0, 1, 0])), Q = diag("
    << short_num(weights_.q[0]) << ", " << short_num(weights_.q[1]) << ", " << short_num(weights_.q[2]) << ", "
    << short_num(weights_.q[3]) << "), R = " << short_num(weights_.r) << "\n"
    << in << "K = np.array([" << full(K[0]) << ", " << full(K[1]) << ", " << full(K[2]) << ", " << full(K[3]) << "])\n"
    << in << "pole = measured_joint_states[\"" << pole << "\"]\n"
    << in << "dq = measured_arm_position - controller_parameters[\"initial_arm_position\"]\n";
  if (hierarchy)
    o << in << "# Level 1, task space: the task state and the task control (the force on the cart along y)\n"
      << in << "y = measured_ee_pose[4] - controller_parameters[\"initial_ee_pose\"][4]\n"
      << in << "z = np.array([y, pole[\"positions\"][0], measured_ee_twist[4],\n"
      << in << "              pole[\"velocities\"][0]])\n"
      << in << "force_y = -np.dot(K, z)\n"
      << in << "# Level 2, joint space: the force through the Jacobian's y row, a joint PD holding the start\n"
      << in << "# configuration in every direction but the cart's path d, and the gravity torque learned from the\n"
      << in << "# last run (no gravity model is available)\n";
  else
    o << in << "# The cart's displacement along y and its rate from the joints (y = c . dq near the start)\n"
      << in << "y = np.dot(c, dq)\n"
      << in << "z = np.array([y, pole[\"positions\"][0], np.dot(c, measured_arm_velocity),\n"
      << in << "              pole[\"velocities\"][0]])\n"
      << in << "force_y = -np.dot(K, z)\n"
      << in << "# Joint PD holding the start configuration in every direction but the cart's path d, the gravity\n"
      << in << "# torque learned from the last run (no gravity model is available), and the balancing force\n";
  o << in << "# a: the bend of the joint path that keeps the end effector on its line along y (from the chain's\n"
    << in << "# kinematics at the start): the PD holds q0 + a y^2, off the path d\n"
    << in << "a = " << vector_literal(joint_.a) << "\n"
    << in << "e = dq - a * y ** 2\n"
    << in << "S = " << matrix_literal(joint_.S, in) << "\n"
    << in << "D = " << matrix_literal(joint_.D, in) << "\n"
    << in << "g = " << vector_literal(joint_.g) << "\n"
    << in << "return g - S @ e - D @ measured_arm_velocity + c * force_y\n";
  return o.str();
}

std::string BuiltinDesigner::joint_law_metrics() const {
  std::ostringstream o;
  o << "import numpy as np\n"
    << "def pole_angle(measured_joint_states):\n"
    << "    return measured_joint_states[\"" << pole_joint_ << "\"][\"positions\"][0]\n"
    << "\n"
    << "def cart_displacement(measured_ee_pose, controller_parameters):\n"
    << "    return measured_ee_pose[4] - controller_parameters[\"initial_ee_pose\"][4]\n";
  for (Eigen::Index i = 0; i < joint_.q0.size(); ++i)
    o << "\n"
      << "def joint_offset_" << i + 1 << "(measured_arm_position, controller_parameters):\n"
      << "    return measured_arm_position[" << i << "] - controller_parameters[\"initial_arm_position\"][" << i
      << "]\n";
  return o.str();
}

// From the last time series' final joint offsets and pole angle: the torque the law applied at the end of the
// run (at rest) is the gravity torque there; it becomes the next design's constant g. Returns the reasons.
std::vector<std::string> BuiltinDesigner::learn_gravity(const std::string& evidence) {
  const Eigen::Index n = joint_.q0.size();
  Eigen::VectorXd dq = Eigen::VectorXd::Constant(n, std::nan(""));
  double theta = std::nan("");
  static const std::regex final_re(R"(^- (joint_offset_(\d+)|pole_angle): [^\n]*; final ([-+0-9.eE]+|nan|inf|-inf);)");
  std::istringstream in(evidence);
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (!std::regex_search(line, m, final_re)) continue;
    double v = std::nan("");
    try {
      v = std::stod(m.str(3));
    } catch (const std::exception&) {
    }
    if (m.str(1) == "pole_angle") theta = v;
    else if (const int k = std::stoi(m.str(2)); k >= 1 && k <= n) dq[k - 1] = v;
  }
  if (!dq.allFinite() || !std::isfinite(theta)) return {};
  // Far from the start (the arm or the pole fell), the final state tells nothing about the start's gravity.
  if (dq.cwiseAbs().maxCoeff() > 0.3 || std::abs(theta) > 0.5)
    return {"the last run ended far from the start (max joint offset " + short_num(dq.cwiseAbs().maxCoeff()) +
            " rad, pole angle " + short_num(theta) + " rad): no gravity estimate from it"};
  const double y = joint_.c.dot(dq);
  const Eigen::Vector4d z(y, theta, 0.0, 0.0);
  joint_.g = joint_.g - joint_.S * (dq - joint_.a * y * y) + joint_.c * (-lqr_gain().dot(z));  // the gain of the design that ran
  ++joint_.gravity_updates;
  return {"the joints ended offset from the start by up to " + short_num(dq.cwiseAbs().maxCoeff()) +
          " rad under gravity: the torque my law applied there (at rest) becomes the constant gravity torque g = " +
          format_vector(joint_.g, 4)};
}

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
  const Eigen::RowVector4d K = lqr_gain();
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
    << "    K = np.array([" << full(K[0]) << ", " << full(K[1]) << ", " << full(K[2]) << ", " << full(K[3]) << "])\n"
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
                 "tracking_controller = PoseForceController(tracking_model, force_control_axis_mask=[0, 0, 0, 0, 1, 0],\n"
                 "                                          velocity_weighted_redundancy=1)\n");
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
         "(gravity of the arm, the cart and the pole compensated by the arm-with-objects model). The arm is redundant "
         "and its wrist joints are light and slow: the controller shares the arm's motion among the joints by "
         "their velocity limits, not by their inertia.\n\n" +
         block("task_model", tm.str()) +
         block("tracking_model", "tracking_model = setup_arm_with_objects_model(arm_type, object_info)\n") +
         block("task_controller", controller_block()) +
         block("tracking_controller",
               "tracking_controller = PoseForceController(tracking_model, force_control_axis_mask=[0, 0, 0, 0, 1, 0],\n"
                 "                                          velocity_weighted_redundancy=1)\n");
}

std::string BuiltinDesigner::data_flow_answer() const {
  if ((mode_ == "api" || mode_ == "hierarchy") && balance_ && joint_.ok)
    return std::string(mode_ == "hierarchy"
                           ? "Two levels in one function. Task level: the task state z = [y, theta, y', theta'] "
                             "(the end effector's y from its start and its rate, the pole joint's angle and rate) "
                             "and the task control, the force on the cart along world y from an LQR designed "
                             "offline on the cart-pole linearized about the upright pole. Joint level: "
                           : "The joint torques directly from the joint measurements: the cart's displacement "
                             "along y and its rate from the joints through the start Jacobian's y row, an LQR "
                             "force on the cart designed offline on the cart-pole linearized about the upright "
                             "pole, and then: ") +
           "that force enters the joints through the y row c of the start Jacobian J, which I computed from the body "
           "poses and the joints' axes at the start (as the measurement list gives them); a joint PD holds the start "
           "configuration in every direction except the least-norm joint path d = J^+ e_y that moves the end "
           "effector along y alone (so it does not resist the cart's motion), about the bent "
           "path q0 + a y^2 that keeps the end effector on its line along y (from the chain's kinematics, which the "
           "same body poses give), stiff enough to follow the cart; no robot model is available, so there is no "
           "gravity compensation yet: I learn a constant gravity torque from the joint offsets of the runs in the "
           "parameter dialogue. The cart-pole's cart mass is the cart's " +
           short_num(cart_pole_.cart_mass) + " kg plus arm_inertia_along([0, 1, 0]) = " + short_num(arm_inertia_) +
           " kg (a lower bound of the arm's inertia along d: no motion of the end effector along y alone has "
           "less).\n\n" +
           block("tracking_converter", joint_law_converter());
  if (mode_ == "api" || mode_ == "hierarchy")
    return "Without templates there is no robot model in the code, and I have no balancing rule for this scene or "
           "this arm (no cart-pole, or body poses of an arm chain I do not know): the best I can write is a joint "
           "PD that holds the start configuration (wrist damping kept below the 1 kHz sampled-data limit).\n\n" +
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
  if (door_.planned && mode_ == "full" && !balance_) return door_parameters_answer(evidence, failed);
  if (wipe_.seen && mode_ == "full" && !balance_) return wipe_parameters_answer(failed);
  auto has = [&](const std::string& n) { return std::find(failed.begin(), failed.end(), n) != failed.end(); };
  const bool joint_law = (mode_ == "api" || mode_ == "hierarchy") && balance_ && joint_.ok;
  if (joint_law) return joint_law_parameters_answer(evidence, failed);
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
  if (has("actuator_limits")) {
    weights_.r *= 2.0;
    reasons.push_back(kJointLimitsRule);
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

std::string BuiltinDesigner::joint_law_parameters_answer(const std::string& evidence,
                                                         const std::vector<std::string>& failed) {
  auto has = [&](const std::string& n) { return std::find(failed.begin(), failed.end(), n) != failed.end(); };
  const std::string metrics = joint_law_metrics();
  if (failed.empty())
    return "Every success check passed and the verifier raised no finding, so I keep the design and only name the "
           "metrics to watch.\n\n" +
           block("metrics", metrics);
  // The gravity estimate first: it uses the gain of the design that ran.
  const int updates_before = joint_.gravity_updates;
  std::vector<std::string> reasons = learn_gravity(evidence);
  const bool learned = joint_.gravity_updates > updates_before;
  if (evidence.find("- joint_offset_1:") == std::string::npos)
    reasons.push_back("the end effector's x, z or orientation drift comes from gravity, which nothing compensates "
                      "yet: I add the joint offsets to the metrics, whose final values in the next run give the "
                      "gravity torque");
  // Gain changes only when the run says the balancing itself fails, one rule per finding.
  if (has("ee_y_travel") || has("ee_y_final")) {
    weights_.q[0] *= 4.0;
    weights_.q[2] *= 2.0;
    reasons.push_back("the cart travels too far or does not come back: heavier weights on y and y'");
  }
  if (has("pole_settled") && !learned) {
    weights_.q[1] *= 4.0;
    reasons.push_back("the pole does not settle in time: heavier weight on the angle");
  }
  // A sampled-data instability of a loop that is stable in continuous time: the damping is too high for some
  // joint mode's inertia at the 1 kHz rate (plant_stability names only the one-period map's spectral radius).
  static const std::regex sampled_only(R"(- plant_stability: refuted: the one-period sampled-data map)");
  const bool sampled = std::regex_search(evidence, sampled_only);
  if (sampled) {
    joint_.kd /= 2.0;
    joint_.D = free_along(joint_.kd.asDiagonal(), joint_.d);
    reasons.push_back("the loop is stable in continuous time but not at the 1 kHz control rate: a joint mode of "
                      "small inertia is overdamped for the sampling period, so I halve the joint damping");
  }
  if (learned && (has("ee_orientation") || has("ee_x")) && !has("ee_z")) {
    weights_.q[0] *= 2.0;
    reasons.push_back("with gravity held, the pose errors left grow with the cart's travel (the joint path d is "
                      "straight only to first order): a heavier weight on y");
  }
  // No rule for actuator_limits here: softer LQR weights barely change the wrist's rate under this law (measured
  // 1.16 -> 1.15 of Actuator5's limit with R doubled), whose torques c F drive the light wrist joints directly.
  if (!sampled && (has("plant_stability") || has("run_completed") || has("task_convergence"))) {
    effective_cart_mass_ *= 2.0;
    reasons.push_back("the closed loop is unstable or diverges: the arm's inertia along the cart's path is larger "
                      "than the lower bound I used, so I double the cart mass of the LQR model (M = " +
                      short_num(effective_cart_mass_) + " kg)");
  }
  if (reasons.empty()) {
    weights_.r *= 2.0;
    reasons.push_back("a finding I have no specific rule for: a heavier force weight R (gentler pushes)");
  }
  std::string text = "From the evidence: ";
  for (std::size_t i = 0; i < reasons.size(); ++i) text += (i ? "; " : "") + reasons[i];
  return text + ".\n\n" + block("metrics", metrics) + block("tracking_converter", joint_law_converter());
}

std::string BuiltinDesigner::summary_answer(int dialogue) const {
  std::ostringstream o;
  if (door_.planned && mode_ == "full" && !balance_) return door_summary(dialogue);
  if (wipe_.seen && mode_ == "full" && !balance_) return wipe_summary(dialogue);
  if (!balance_) return "The design holds the end effector at its start pose; no skill-specific control.";
  if ((mode_ == "api" || mode_ == "hierarchy") && joint_.ok && dialogue != 1) {
    if (dialogue == 2)
      return "Converter: tau = g - S (dq - a y^2) - D dq' + c F, with dq = q - q0, y the cart's displacement along "
             "y, F = -K [y, theta, y', theta'] the cart-pole LQR force, S and D a joint PD free along the cart's "
             "joint path d, a the path's bend, c the start Jacobian's y row, g the gravity torque (zero until "
             "learned from the joint offsets of a run).";
    o << "Gravity torque learned " << joint_.gravity_updates << " time(s) from the joint offsets, g = "
      << format_vector(joint_.g, 4) << "; weights Q = diag(" << short_num(weights_.q[0]) << ", "
      << short_num(weights_.q[1]) << ", " << short_num(weights_.q[2]) << ", " << short_num(weights_.q[3])
      << "), R = " << short_num(weights_.r) << ", cart mass " << short_num(effective_cart_mass_) << " kg, after "
      << parameter_turns_ << " parameter turn(s).";
    return o.str();
  }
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
  if (!joint_.ok) read_arm(opening);
  read_door(opening);
  read_pick_place(opening);
  if (door_.seen && !door_.planned) plan_door();
  read_wipe(opening);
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
  const bool summary =
      messages.size() > 2 && starts_with(last, prompt_prefix(kSummaries[dialogue - 1], prompts_dir_));
  if (pick_place_ && mode_ == "full") return pick_place_answer(dialogue, last, summary);
  if (summary) return summary_answer(dialogue);
  if (door_.planned && mode_ == "full" && !balance_) {
    if (dialogue == 1) return door_strategy_answer();
    if (dialogue == 2) return door_data_flow_answer();
  }
  if (wipe_.seen && mode_ == "full" && !balance_) {
    if (dialogue == 1) return wipe_strategy_answer();
    if (dialogue == 2) return wipe_data_flow_answer();
  }
  switch (dialogue) {
    case 1: return strategy_answer();
    case 2: return data_flow_answer();
    default: return parameters_answer(last);
  }
}

}  // namespace mcv::synth
