#include "controllers/arm_controllers.h"

#include <algorithm>
#include <cmath>

#include "controllers/pose_math.h"
#include "core/error.h"

namespace mcv::controllers {
namespace {

void require_gains(const Eigen::VectorXd& v, const std::string& where) {
  require(v.allFinite() && (v.array() >= 0.0).all(), where + ": gains must be finite and non-negative");
}

// An optional 6-vector input port, zero when unwired.
Vector6d optional6(const PortValues& inputs, const char* name) {
  const auto it = inputs.find(name);
  return it == inputs.end() ? Vector6d::Zero() : Vector6d(it->second);
}

Eigen::VectorXd optional_n(const PortValues& inputs, const char* name, int n) {
  const auto it = inputs.find(name);
  return it == inputs.end() ? Eigen::VectorXd::Zero(n) : it->second;
}

std::string arm_doc_suffix() {
  return " Torques saturate at the effort limits; the controller reports which joints saturated.";
}

// ---- factories: controllers from template arguments; absent gains keep the defaults of the gains structs ----

const ArmModel& arm_model(const TemplateArguments& a) { return std::get<ArmModel>(a.model("model")); }

Vector6d gain6(const TemplateArguments& a, const std::string& name, const Vector6d& fallback) {
  const Eigen::VectorXd v = a.vector(name, fallback);
  // Checked here: the conversion to Vector6d does not check the size in a release build.
  require(v.size() == 6, a.template_name() + ": argument \"" + name + "\" has " + std::to_string(v.size()) +
                             " entries, expected 6");
  return v;
}

ControllerMaker make_pose_force(const TemplateArguments& a) {
  const ArmModel m = arm_model(a);
  PoseForceGains g;
  g.pose_stiffness = gain6(a, "pose_stiffness", g.pose_stiffness);
  g.pose_damping = gain6(a, "pose_damping", g.pose_damping);
  g.nullspace_damping = a.number("nullspace_damping", g.nullspace_damping);
  g.velocity_weighted_redundancy = a.number("velocity_weighted_redundancy", g.velocity_weighted_redundancy);
  const Eigen::VectorXd mask = a.vector("force_control_axis_mask", Eigen::VectorXd::Zero(6));
  return [=] { return std::make_unique<PoseForceController>(m, mask, g); };
}

ControllerMaker make_cartesian_stiffness(const TemplateArguments& a) {
  const ArmModel m = arm_model(a);
  CartesianStiffnessGains g;
  g.cartesian_stiffness = gain6(a, "cartesian_stiffness", g.cartesian_stiffness);
  g.cartesian_damping = gain6(a, "cartesian_damping", g.cartesian_damping);
  g.nullspace_damping = a.number("nullspace_damping", g.nullspace_damping);
  g.nullspace_stiffness = a.number("nullspace_stiffness", g.nullspace_stiffness);
  return [=] { return std::make_unique<CartesianStiffnessController>(m, g); };
}

ControllerMaker make_joint_stiffness(const TemplateArguments& a) {
  const ArmModel m = arm_model(a);
  // Empty gains: the inertia-scaled defaults (see the constructor).
  const JointStiffnessGains g{a.vector("joint_stiffness", Eigen::VectorXd()),
                              a.vector("joint_damping", Eigen::VectorXd())};
  return [=] { return std::make_unique<JointStiffnessController>(m, g); };
}

ControllerMaker make_identity(const TemplateArguments& a) {
  const ArmModel m = arm_model(a);
  return [=] { return std::make_unique<IdentityController>(m); };
}

}  // namespace

// ---------------------------------------------------------------------------------------------------------------
// Shared machinery

namespace {

// damped_inverse on a matrix type: Eigen's dynamic type in general, and one with fixed 6 x 6 storage for the
// operational-space matrices of the controllers (no heap allocation, unrolled small loops).
template <typename Matrix>
Eigen::MatrixXd damped_inverse_of(const Eigen::MatrixXd& G, double delta) {
  const Eigen::SelfAdjointEigenSolver<Matrix> eig(Matrix(0.5 * (G + G.transpose())));
  using Vector = typename Eigen::SelfAdjointEigenSolver<Matrix>::RealVectorType;
  const Vector s = eig.eigenvalues().cwiseMax(0.0);
  const double floor2 = std::pow(delta * s.maxCoeff(), 2);
  Vector d(s.size());
  for (Eigen::Index i = 0; i < s.size(); ++i) d[i] = s[i] > 0.0 ? s[i] / (s[i] * s[i] + floor2) : 0.0;
  return eig.eigenvectors() * d.asDiagonal() * eig.eigenvectors().transpose();
}

}  // namespace

Eigen::MatrixXd damped_inverse(const Eigen::MatrixXd& G, double delta) {
  if (G.size() == 0) return G;
  if (G.rows() <= 6 && G.cols() <= 6) {
    return damped_inverse_of<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>>(G, delta);
  }
  return damped_inverse_of<Eigen::MatrixXd>(G, delta);
}

Eigen::Matrix<double, 6, 6> operational_space_inertia(const Eigen::MatrixXd& J, const Eigen::MatrixXd& Minv,
                                                      double delta) {
  return damped_inverse(J * Minv * J.transpose(), delta);
}

ArmController::ArmController(const ArmModel& model) : model_(model) {
  const std::unique_ptr<models::Plant> plant = model_.make_plant();
  n_arm_ = plant->n_arm();
  nq_ = plant->nq();
  effort_limits_ = plant->effort_limits();
  velocity_limits_.resize(n_arm_);
  for (int i = 0; i < n_arm_; ++i) velocity_limits_[i] = plant->joints()[i].velocity_limit;
  for (int i = n_arm_; i < nq_; ++i) object_joints_.push_back(plant->joints()[i].name);
  reference_mass_matrix_ = plant->mass_matrix();
  joint_damping_ = Eigen::VectorXd::Zero(nq_);
  if (plant->spec().options.joint_damping) {
    for (int i = 0; i < nq_; ++i) joint_damping_[i] = plant->joints()[i].damping;
  }
}

Eigen::VectorXd ArmController::compensation(const models::Plant& plant) const {
  return plant.bias_forces() + joint_damping_.cwiseProduct(plant.qdot());
}

std::unique_ptr<ControllerWorkspace> ArmController::make_workspace() const {
  return std::make_unique<ArmWorkspace>(model_.make_plant());
}

models::Plant& ArmController::load_state(const models::Measurements& y, ControllerWorkspace* ws) const {
  // Messages are built only on failure: this runs on every control tick.
  auto* arm_ws = dynamic_cast<ArmWorkspace*>(ws);
  if (!(arm_ws != nullptr && arm_ws->plant != nullptr && arm_ws->plant->nq() == nq_)) {
    throw InputError(info().name + ": workspace missing or not made by this controller's make_workspace()");
  }
  if (y.arm_position.size() != n_arm_ || y.arm_velocity.size() != n_arm_) {
    throw InputError(info().name + ": measured_arm_position / measured_arm_velocity must have " +
                     std::to_string(n_arm_) + " entries, found " + std::to_string(y.arm_position.size()) + " / " +
                     std::to_string(y.arm_velocity.size()));
  }
  Eigen::VectorXd& q = arm_ws->q;
  Eigen::VectorXd& qdot = arm_ws->qdot;
  q.resize(nq_);
  qdot.resize(nq_);
  q.head(n_arm_) = y.arm_position;
  qdot.head(n_arm_) = y.arm_velocity;
  for (int i = n_arm_; i < nq_; ++i) {
    const std::string& name = object_joints_[i - n_arm_];
    const auto it = y.joint_states.find(name);
    if (!(it != y.joint_states.end() && it->second.positions.size() == 1 && it->second.velocities.size() == 1)) {
      throw InputError(info().name + ": measured_joint_states lacks the 1-DoF object joint \"" + name +
                       "\" of its model");
    }
    q[i] = it->second.positions[0];
    qdot[i] = it->second.velocities[0];
  }
  models::Plant& plant = *arm_ws->plant;
  plant.set_state(q, qdot);
  return plant;
}

ArmWorkspace& ArmController::load_dynamics(const models::Measurements& y, ControllerWorkspace* ws) const {
  models::Plant& plant = load_state(y, ws);
  auto& arm_ws = static_cast<ArmWorkspace&>(*ws);  // load_state checked the type
  plant.evaluate_dynamics(arm_ws.terms);
  return arm_ws;
}

ControllerOutput ArmController::saturate(const Eigen::VectorXd& tau, const Eigen::VectorXd& state) const {
  if (!tau.allFinite()) throw InputError(info().name + ": computed a non-finite torque");
  ControllerOutput out;
  Eigen::VectorXd clipped = tau.cwiseMin(effort_limits_).cwiseMax(-effort_limits_);
  out.saturated.resize(n_arm_);
  for (int i = 0; i < n_arm_; ++i) out.saturated[i] = clipped[i] != tau[i];
  out.outputs["tau"] = std::move(clipped);
  out.next_state = state;
  return out;
}

Eigen::VectorXd ArmController::nullspace_damping(const Eigen::MatrixXd& M, const Eigen::MatrixXd& Minv,
                                                 const Eigen::MatrixXd& J, const Eigen::MatrixXd& Lambda,
                                                 const Eigen::VectorXd& qdot, double k) const {
  // Arm blocks only: object joints are unactuated, and with Minv_aa = (M^-1)_aa the projected torque satisfies
  // J_a Minv_aa tau = 0 exactly, i.e. it does not accelerate the end effector even with free objects attached.
  const Eigen::MatrixXd Ja = J.leftCols(n_arm_);
  const Eigen::MatrixXd Jbar = Minv.topLeftCorner(n_arm_, n_arm_) * Ja.transpose() * Lambda;
  const Eigen::VectorXd tau0 = -k * (M.topLeftCorner(n_arm_, n_arm_) * qdot.head(n_arm_));
  return tau0 - Ja.transpose() * (Jbar.transpose() * tau0);
}

Eigen::VectorXd ArmController::limit_weighted_nullspace(const Eigen::MatrixXd& M, const Eigen::MatrixXd& Minv,
                                                        const Eigen::MatrixXd& J, const Eigen::MatrixXd& Lambda,
                                                        const Eigen::VectorXd& qdot, const Eigen::VectorXd& tau_task,
                                                        double k, double delta) const {
  const Eigen::MatrixXd Ja = J.leftCols(n_arm_);
  const Eigen::MatrixXd WinvJt = velocity_limits_.cwiseAbs2().asDiagonal() * Ja.transpose();
  const Eigen::MatrixXd JW = WinvJt * damped_inverse(Ja * WinvJt, delta);
  const Eigen::MatrixXd P = Eigen::MatrixXd::Identity(n_arm_, n_arm_) - JW * Ja;
  const Eigen::VectorXd qddot_task = (Minv * tau_task).head(n_arm_);
  const Eigen::VectorXd tau0 = -(M.topLeftCorner(n_arm_, n_arm_) * (P * (qddot_task + k * qdot.head(n_arm_))));
  const Eigen::MatrixXd Jbar = Minv.topLeftCorner(n_arm_, n_arm_) * Ja.transpose() * Lambda;
  return tau0 - Ja.transpose() * (Jbar.transpose() * tau0);
}

void ArmController::require_velocity_limits(const std::string& who) const {
  for (int i = 0; i < n_arm_; ++i)
    require(std::isfinite(velocity_limits_[i]) && velocity_limits_[i] > 0.0,
            who + ": arm joint " + std::to_string(i + 1) + " of the model has no positive velocity limit in its "
                  "URDF, which a velocity-weighted redundancy resolution needs");
}

// ---------------------------------------------------------------------------------------------------------------
// PoseForceController

PoseForceController::PoseForceController(const ArmModel& model, const Eigen::VectorXd& force_control_axis_mask,
                                         const PoseForceGains& gains)
    : ArmController(model), gains_(gains) {
  require(force_control_axis_mask.size() == 6,
          "PoseForceController: force_control_axis_mask has " + std::to_string(force_control_axis_mask.size()) +
              " entries, expected 6 (rotation first: [rx, ry, rz, x, y, z])");
  for (int i = 0; i < 6; ++i) {
    const double m = force_control_axis_mask[i];
    require(m == 0.0 || m == 1.0, "PoseForceController: force_control_axis_mask[" + std::to_string(i) +
                                      "] is " + std::to_string(m) + ", expected 0 (pose) or 1 (force)");
  }
  mask_ = force_control_axis_mask;
  for (int i = 0; i < 6; ++i) (mask_[i] == 1.0 ? force_index_ : pose_index_).push_back(i);
  require_gains(gains_.pose_stiffness, "PoseForceController: pose_stiffness");
  require_gains(gains_.pose_damping, "PoseForceController: pose_damping");
  require(std::isfinite(gains_.nullspace_damping) && gains_.nullspace_damping >= 0.0 &&
              std::isfinite(gains_.singularity_damping) && gains_.singularity_damping >= 0.0,
          "PoseForceController: nullspace_damping and singularity_damping must be finite and non-negative");
  require(gains_.velocity_weighted_redundancy == 0.0 || gains_.velocity_weighted_redundancy == 1.0,
          "PoseForceController: velocity_weighted_redundancy is " + std::to_string(gains_.velocity_weighted_redundancy) +
              ", expected 0 (null space damped only) or 1 (joint motion shared by velocity limits)");
  if (gains_.velocity_weighted_redundancy == 1.0) require_velocity_limits("PoseForceController");
}

const TemplateInfo& PoseForceController::template_info() {
  static const TemplateInfo info = [] {
    TemplateInfo t;
    t.name = "PoseForceController";
    t.description =
        "Hybrid pose/force control in operational space with gravity and Coriolis compensation and null-space "
        "posture damping: pose axes (mask 0) follow the target pose as unit-inertia spring-dampers, decoupled "
        "from the force axes; force axes (mask 1) apply exactly the commanded wrench and meet the arm's "
        "operational-space inertia (Lambda = (J M^-1 J')^-1) with the pose axes held." + arm_doc_suffix();
    t.arguments = {{"model", "model", "", "", "an arm model (setup_arm_model or setup_arm_with_objects_model)"},
                   {"force_control_axis_mask", "vector", "6", "[0, 0, 0, 0, 0, 0]",
                    "rotation first [rx, ry, rz, x, y, z] in the world frame; 1 = force-controlled axis, 0 = pose"}};
    t.inputs = {{"target_pose", "6", "[roll, pitch, yaw, x, y, z] target of the pose axes"},
                {"target_twist", "6", "[wx, wy, wz, vx, vy, vz] target velocity (zero when unwired)", true},
                {"wrench", "6", "[tx, ty, tz, fx, fy, fz] commanded on the force axes (zero when unwired)", true}};
    t.outputs = {{"tau", "n_arm", "joint torques"}};
    t.model_kind = "arm | arm_with_objects";
    t.parameters = {{"pose_stiffness", "vector", "6", "[1600, 1600, 1600, 400, 400, 400]",
                     "1/s^2 per unit operational-space inertia"},
                    {"pose_damping", "vector", "6", "[80, 80, 80, 40, 40, 40]", "1/s; sampled-data stable if Kd T < 2"},
                    {"nullspace_damping", "float", "", "10", "1/s, inertia-scaled joint damping in the null space"},
                    {"velocity_weighted_redundancy", "float", "", "0",
                     "0: the joints move as the dynamically consistent inverse moves them (light wrist joints move "
                     "most); 1: they share the end effector's motion in proportion to their URDF velocity limits "
                     "(weighted least-norm rates; the end effector's dynamics are the same)"}};
    t.obligations = {"plant_stability", "interface"};
    t.factory = ControllerFactory(make_pose_force);
    return t;
  }();
  return info;
}

std::vector<ResolvedPort> PoseForceController::input_ports() const {
  return {{"target_pose", 6, false}, {"target_twist", 6, true}, {"wrench", 6, true}};
}
std::vector<ResolvedPort> PoseForceController::output_ports() const { return {{"tau", n_arm_, false}}; }

std::optional<double> PoseForceController::error_settling_time() const {
  double slowest = 0.0;
  for (int i : pose_index_) {
    const std::optional<double> t = second_order_settling_time(gains_.pose_stiffness(i), gains_.pose_damping(i));
    if (!t) return std::nullopt;
    slowest = std::max(slowest, *t);
  }
  return slowest;
}

ControllerOutput PoseForceController::compute(const models::Measurements& y, const PortValues& inputs,
                                              const Eigen::VectorXd& state, ControllerWorkspace* ws) const {
  check_inputs(inputs);
  const ArmWorkspace& aw = load_dynamics(y, ws);
  const Eigen::MatrixXd& M = aw.terms.M;
  const Eigen::MatrixXd Minv = M.llt().solve(Eigen::MatrixXd::Identity(nq_, nq_));
  const Eigen::MatrixXd& J = aw.terms.J;
  const Eigen::VectorXd& qdot = aw.qdot;
  const Vector6d e = pose_error(Vector6d(inputs.at("target_pose")), aw.terms.pose);
  const Vector6d v = J * qdot;
  const Vector6d a = gains_.pose_stiffness.cwiseProduct(e) +
                     gains_.pose_damping.cwiseProduct(optional6(inputs, "target_twist") - v);
  const Vector6d w = optional6(inputs, "wrench");

  // Split G = J M^-1 J' into pose (p) and force (f) blocks; F_f = w_f, F_p = G_pp^-1 (a_p - G_pf w_f).
  const Eigen::Matrix<double, 6, 6> G = J * Minv * J.transpose();
  Vector6d F = Vector6d::Zero();
  const int np = static_cast<int>(pose_index_.size()), nf = 6 - np;
  Eigen::MatrixXd Gpp(np, np), Gpf(np, nf);
  Eigen::VectorXd ap(np), wf(nf);
  for (int i = 0; i < np; ++i) {
    ap[i] = a[pose_index_[i]];
    for (int j = 0; j < np; ++j) Gpp(i, j) = G(pose_index_[i], pose_index_[j]);
    for (int j = 0; j < nf; ++j) Gpf(i, j) = G(pose_index_[i], force_index_[j]);
  }
  for (int j = 0; j < nf; ++j) wf[j] = w[force_index_[j]];
  const Eigen::VectorXd Fp = damped_inverse(Gpp, gains_.singularity_damping) * (ap - Gpf * wf);
  for (int i = 0; i < np; ++i) F[pose_index_[i]] = Fp[i];
  for (int j = 0; j < nf; ++j) F[force_index_[j]] = wf[j];
  const Eigen::Matrix<double, 6, 6> Lambda = damped_inverse(G, gains_.singularity_damping);

  const Eigen::VectorXd tau_task = J.transpose() * F;
  const Eigen::VectorXd null =
      gains_.velocity_weighted_redundancy == 1.0
          ? limit_weighted_nullspace(M, Minv, J, Lambda, qdot, tau_task, gains_.nullspace_damping,
                                     gains_.singularity_damping)
          : nullspace_damping(M, Minv, J, Lambda, qdot, gains_.nullspace_damping);
  const Eigen::VectorXd tau = (tau_task + aw.terms.bias + joint_damping_.cwiseProduct(qdot)).head(n_arm_) + null;
  return saturate(tau, state);
}

// ---------------------------------------------------------------------------------------------------------------
// CartesianStiffnessController

CartesianStiffnessController::CartesianStiffnessController(const ArmModel& model,
                                                           const CartesianStiffnessGains& gains)
    : ArmController(model), gains_(gains) {
  require_gains(gains_.cartesian_stiffness, "CartesianStiffnessController: cartesian_stiffness");
  require_gains(gains_.cartesian_damping, "CartesianStiffnessController: cartesian_damping");
  require(std::isfinite(gains_.nullspace_damping) && gains_.nullspace_damping >= 0.0 &&
              std::isfinite(gains_.nullspace_stiffness) && gains_.nullspace_stiffness >= 0.0 &&
              std::isfinite(gains_.singularity_damping) && gains_.singularity_damping >= 0.0,
          "CartesianStiffnessController: nullspace_damping, nullspace_stiffness and singularity_damping must be "
          "finite and non-negative");
}

const TemplateInfo& CartesianStiffnessController::template_info() {
  static const TemplateInfo info = [] {
    TemplateInfo t;
    t.name = "CartesianStiffnessController";
    t.description =
        "Compliant Cartesian spring-damper at the end effector with gravity and Coriolis compensation: "
        "tau = J' (K e + D (v_d - v) + w) + b + N' M (k_posture (q_posture - q) - k_null qdot), N' the "
        "dynamically consistent null-space projector (a posture spring and damping that do not move the end "
        "effector: how a redundant arm keeps its joints away from their limits). Yields to contact forces "
        "(doors, wiping)." +
        arm_doc_suffix();
    t.arguments = {{"model", "model", "", "", "an arm model (setup_arm_model or setup_arm_with_objects_model)"}};
    t.inputs = {{"target_pose", "6", "[roll, pitch, yaw, x, y, z] rest pose of the spring"},
                {"target_twist", "6", "[wx, wy, wz, vx, vy, vz] target velocity (zero when unwired)", true},
                {"wrench", "6", "[tx, ty, tz, fx, fy, fz] feedforward wrench (zero when unwired)", true},
                {"nullspace_posture", "n_arm", "joint angles the null-space spring pulls towards (unwired: none)",
                 true}};
    t.outputs = {{"tau", "n_arm", "joint torques"}};
    t.model_kind = "arm | arm_with_objects";
    t.parameters = {{"cartesian_stiffness", "vector", "6", "[10, 10, 10, 500, 500, 500]", "N m/rad, N/m"},
                    {"cartesian_damping", "vector", "6", "[0.07, 0.07, 0.07, 40, 40, 40]",
                     "N m s/rad, N s/m; rotational damping d needs d T / I < 2 on the wrist (I ~ 2.7e-4 kg m^2)"},
                    {"nullspace_stiffness", "float", "", "0", "1/s^2 per unit inertia, towards nullspace_posture"},
                    {"nullspace_damping", "float", "", "10", "1/s per unit inertia, in the null space"}};
    t.obligations = {"plant_stability", "impedance_passivity", "interface"};
    t.factory = ControllerFactory(make_cartesian_stiffness);
    return t;
  }();
  return info;
}

std::vector<ResolvedPort> CartesianStiffnessController::input_ports() const {
  return {{"target_pose", 6, false}, {"target_twist", 6, true}, {"wrench", 6, true}, {"nullspace_posture", n_arm_, true}};
}
std::vector<ResolvedPort> CartesianStiffnessController::output_ports() const { return {{"tau", n_arm_, false}}; }

ControllerOutput CartesianStiffnessController::compute(const models::Measurements& y, const PortValues& inputs,
                                                       const Eigen::VectorXd& state, ControllerWorkspace* ws) const {
  check_inputs(inputs);
  const ArmWorkspace& aw = load_dynamics(y, ws);
  const Eigen::MatrixXd& J = aw.terms.J;
  const Eigen::VectorXd& qdot = aw.qdot;
  const Vector6d e = pose_error(Vector6d(inputs.at("target_pose")), aw.terms.pose);
  const Vector6d v = J * qdot;
  const Vector6d F = gains_.cartesian_stiffness.cwiseProduct(e) +
                     gains_.cartesian_damping.cwiseProduct(optional6(inputs, "target_twist") - v) +
                     optional6(inputs, "wrench");
  Eigen::VectorXd tau = J.transpose() * F + aw.terms.bias + joint_damping_.cwiseProduct(qdot);
  const auto posture = inputs.find("nullspace_posture");
  if (posture != inputs.end() && gains_.nullspace_stiffness > 0.0) {
    const Eigen::MatrixXd& M = aw.terms.M;
    const Eigen::MatrixXd Minv = M.llt().solve(Eigen::MatrixXd::Identity(nq_, nq_));
    const Eigen::MatrixXd Lambda = operational_space_inertia(J, Minv, gains_.singularity_damping);
    const Eigen::MatrixXd Maa = M.topLeftCorner(n_arm_, n_arm_);
    const Eigen::VectorXd tau0 = Maa * (gains_.nullspace_stiffness * (posture->second - y.arm_position) -
                                        gains_.nullspace_damping * qdot.head(n_arm_));
    const Eigen::MatrixXd Ja = J.leftCols(n_arm_);
    const Eigen::MatrixXd Jbar = Minv.topLeftCorner(n_arm_, n_arm_) * Ja.transpose() * Lambda;
    tau.head(n_arm_) += tau0 - Ja.transpose() * (Jbar.transpose() * tau0);
  } else if (gains_.nullspace_damping > 0.0) {
    const Eigen::MatrixXd& M = aw.terms.M;
    const Eigen::MatrixXd Minv = M.llt().solve(Eigen::MatrixXd::Identity(nq_, nq_));
    tau.head(n_arm_) += nullspace_damping(M, Minv, J, operational_space_inertia(J, Minv, gains_.singularity_damping),
                                          qdot, gains_.nullspace_damping);
  }
  return saturate(tau.head(n_arm_), state);
}

// ---------------------------------------------------------------------------------------------------------------
// JointStiffnessController

JointStiffnessController::JointStiffnessController(const ArmModel& model, const JointStiffnessGains& gains)
    : ArmController(model) {
  constexpr double kDefaultBandwidth = 20.0;  // rad/s
  const Eigen::VectorXd diag = reference_mass_matrix_.diagonal().head(n_arm_);
  stiffness_ = gains.joint_stiffness.size() == 0 ? Eigen::VectorXd(kDefaultBandwidth * kDefaultBandwidth * diag)
                                                 : gains.joint_stiffness;
  damping_ = gains.joint_damping.size() == 0 ? Eigen::VectorXd(2.0 * kDefaultBandwidth * diag) : gains.joint_damping;
  require(stiffness_.size() == n_arm_ && damping_.size() == n_arm_,
          "JointStiffnessController: joint_stiffness and joint_damping must have " + std::to_string(n_arm_) +
              " entries (one per arm joint), found " + std::to_string(stiffness_.size()) + " and " +
              std::to_string(damping_.size()));
  require_gains(stiffness_, "JointStiffnessController: joint_stiffness");
  require_gains(damping_, "JointStiffnessController: joint_damping");
}

const TemplateInfo& JointStiffnessController::template_info() {
  static const TemplateInfo info = [] {
    TemplateInfo t;
    t.name = "JointStiffnessController";
    t.description =
        "Joint-space spring-damper with gravity and Coriolis compensation: tau = b(q, qdot) + K (q_d - q) + "
        "D (qdot_d - qdot) + tau_ff." + arm_doc_suffix();
    t.arguments = {{"model", "model", "", "", "an arm model (setup_arm_model or setup_arm_with_objects_model)"}};
    t.inputs = {{"q_desired", "n_arm", "joint position targets, rad"},
                {"qdot_desired", "n_arm", "joint velocity targets, rad/s (zero when unwired)", true},
                {"tau_feedforward", "n_arm", "added joint torques, N m (zero when unwired)", true}};
    t.outputs = {{"tau", "n_arm", "joint torques"}};
    t.model_kind = "arm | arm_with_objects";
    t.parameters = {{"joint_stiffness", "vector", "n_arm", "400 M_ii(q_ref)", "N m/rad"},
                    {"joint_damping", "vector", "n_arm", "40 M_ii(q_ref)",
                     "N m s/rad; sampled-data stable only if D_i T / M_ii < 2 (Gen3 wrist: D_7 < 0.54 at 1 kHz)"}};
    t.obligations = {"plant_stability", "interface"};
    t.factory = ControllerFactory(make_joint_stiffness);
    return t;
  }();
  return info;
}

std::vector<ResolvedPort> JointStiffnessController::input_ports() const {
  return {{"q_desired", n_arm_, false}, {"qdot_desired", n_arm_, true}, {"tau_feedforward", n_arm_, true}};
}
std::vector<ResolvedPort> JointStiffnessController::output_ports() const { return {{"tau", n_arm_, false}}; }

ControllerOutput JointStiffnessController::compute(const models::Measurements& y, const PortValues& inputs,
                                                   const Eigen::VectorXd& state, ControllerWorkspace* ws) const {
  check_inputs(inputs);
  models::Plant& plant = load_state(y, ws);
  const Eigen::VectorXd tau =
      compensation(plant).head(n_arm_) + stiffness_.cwiseProduct(inputs.at("q_desired") - y.arm_position) +
      damping_.cwiseProduct(optional_n(inputs, "qdot_desired", n_arm_) - y.arm_velocity) +
      optional_n(inputs, "tau_feedforward", n_arm_);
  return saturate(tau, state);
}

// ---------------------------------------------------------------------------------------------------------------
// IdentityController

IdentityController::IdentityController(const ArmModel& model) : ArmController(model) {}

const TemplateInfo& IdentityController::template_info() {
  static const TemplateInfo info = [] {
    TemplateInfo t;
    t.name = "IdentityController";
    t.description = "Passes joint torques through unchanged (no compensation)." + arm_doc_suffix();
    t.arguments = {{"model", "model", "", "", "an arm model (setup_arm_model or setup_arm_with_objects_model)"}};
    t.inputs = {{"tau", "n_arm", "joint torques, N m"}};
    t.outputs = {{"tau", "n_arm", "the same torques, saturated"}};
    t.model_kind = "arm | arm_with_objects";
    t.obligations = {"interface"};
    t.factory = ControllerFactory(make_identity);
    return t;
  }();
  return info;
}

std::vector<ResolvedPort> IdentityController::input_ports() const { return {{"tau", n_arm_, false}}; }
std::vector<ResolvedPort> IdentityController::output_ports() const { return {{"tau", n_arm_, false}}; }

ControllerOutput IdentityController::compute(const models::Measurements&, const PortValues& inputs,
                                             const Eigen::VectorXd& state, ControllerWorkspace*) const {
  check_inputs(inputs);
  return saturate(inputs.at("tau"), state);
}

}  // namespace mcv::controllers
