#include "controllers/safe_controller.h"

#include <cmath>

#include "controllers/small_qp.h"
#include "core/error.h"
#include "geometry/scene_collision.h"

namespace mcv::controllers {

namespace {

class SafeWorkspace final : public ControllerWorkspace {
 public:
  std::unique_ptr<ControllerWorkspace> inner;  // the tracking law's ArmWorkspace (its plant is ours too)
  std::unique_ptr<geometry::SceneCollision> scene;
  models::Plant& plant() { return *static_cast<ArmWorkspace&>(*inner).plant; }
};

SafeWorkspace& safe_workspace(ControllerWorkspace* ws) {
  auto* w = dynamic_cast<SafeWorkspace*>(ws);
  if (w == nullptr) throw InputError("SafeController: workspace missing or not made by its make_workspace()");
  return *w;
}

// grad d . qdot of pair (capsule, obstacle) at the plant's current state.
double rate(const geometry::CollisionWorld& w, models::Plant& plant, int capsule, int obstacle,
            const Eigen::VectorXd& qdot) {
  const auto poses = w.link_poses(plant);
  const geometry::PairDistance d = w.pair_distance(capsule, obstacle, poses[static_cast<std::size_t>(capsule)]);
  return w.gradient(plant, d).dot(qdot);
}

}  // namespace

SafeController::SafeController(const ArmModel& model, const SafeControllerOptions& o)
    : model_(model), options_(o), inner_(model, o.inner) {
  const std::unique_ptr<models::Plant> plant = model_.make_plant();
  n_arm_ = plant->n_arm();
  if (plant->nq() != n_arm_)
    throw InputError("SafeController: the model's scene has object joints; expected static obstacles only");
  effort_ = plant->effort_limits();
  if (!(o.min_distance >= 0.0 && o.safety_gain > 0.0 && o.eta >= 0.0 && o.margin >= 0.0 && o.lookahead >= 0.0 &&
        o.period > 0.0) ||
      !std::isfinite(o.min_distance + o.safety_gain + o.eta + o.margin + o.lookahead + o.period))
    throw InputError("SafeController: expected min_distance >= 0, safety_gain > 0, eta, margin, lookahead >= 0 and "
                     "period > 0");
}

std::vector<ResolvedPort> SafeController::input_ports() const {
  return {{"q_desired", n_arm_, false}, {"qdot_desired", n_arm_, true}, {"carrying", 1, true}};
}

std::vector<ResolvedPort> SafeController::output_ports() const {
  return {{"tau", n_arm_, false}, {"safety_index", 1, false}, {"filter_status", 1, false}};
}

std::unique_ptr<ControllerWorkspace> SafeController::make_workspace() const {
  auto ws = std::make_unique<SafeWorkspace>();
  ws->inner = inner_.make_workspace();
  ws->scene = std::make_unique<geometry::SceneCollision>(ws->plant());
  return ws;
}

SafeSet SafeController::safe_set(models::Plant& plant, const geometry::CollisionWorld& w) const {
  const Eigen::VectorXd q = plant.q(), qdot = plant.qdot();
  const Eigen::MatrixXd M = plant.mass_matrix();
  const Eigen::VectorXd h = inner_.compensation_of(plant);
  const Eigen::LLT<Eigen::MatrixXd> llt(M);
  const double k = options_.safety_gain, dmin2 = options_.min_distance * options_.min_distance;
  SafeSet set;
  set.effort = effort_;
  std::vector<Eigen::RowVectorXd> rows;
  std::vector<double> bounds;
  const std::vector<geometry::PairDistance> pairs = w.distances(w.link_poses(plant));
  const double speed = qdot.lpNorm<Eigen::Infinity>();
  for (const geometry::PairDistance& d : pairs) {
    const Eigen::RowVectorXd grad = w.gradient(plant, d);
    const double d_dot = grad.dot(qdot);
    const double phi = this->phi(d.distance, d_dot);
    set.max_phi = std::max(set.max_phi, phi);
    if (phi < -options_.margin - options_.lookahead) continue;
    // phi_dot <= -eta on the active pairs; below the activation level the rate that reaches it in one period.
    const bool active = phi >= -options_.margin;
    const double allowed = active ? -options_.eta : (-options_.margin - phi) / options_.period;
    double c = 0.0;  // qdot' Hess(d) qdot by a central difference of grad d . qdot along qdot
    if (speed > 0.0) {
      const double step = kCurvatureStep / speed;
      plant.set_q(q + step * qdot);
      const double ahead = rate(w, plant, d.capsule, d.obstacle, qdot);
      plant.set_q(q - step * qdot);
      const double behind = rate(w, plant, d.capsule, d.obstacle, qdot);
      c = (ahead - behind) / (2.0 * step);
      plant.set_state(q, qdot);
    }
    const Eigen::RowVectorXd gMinv = llt.solve(grad.transpose()).transpose();
    rows.push_back(-k * gMinv);
    bounds.push_back(allowed + 2.0 * std::abs(d.distance) * d_dot + k * c - k * gMinv.dot(h));
    set.pairs.push_back({w.capsules()[static_cast<std::size_t>(d.capsule)].label,
                         w.obstacles()[static_cast<std::size_t>(d.obstacle)].name, d.distance, phi, active});
  }
  if (pairs.empty()) set.max_phi = -dmin2;
  set.rows.resize(static_cast<Eigen::Index>(rows.size()), n_arm_);
  set.bounds.resize(static_cast<Eigen::Index>(rows.size()));
  for (std::size_t r = 0; r < rows.size(); ++r) {
    set.rows.row(static_cast<Eigen::Index>(r)) = rows[r];
    set.bounds[static_cast<Eigen::Index>(r)] = bounds[r];
  }
  return set;
}

double SafeController::phi(double d, double d_dot) const {
  // The signed square d |d|: with d^2 a penetration deeper than d_min would count as safe.
  return options_.min_distance * options_.min_distance - d * std::abs(d) - options_.safety_gain * d_dot;
}

double SafeController::max_phi_at(const Eigen::VectorXd& q, const Eigen::VectorXd& qdot, bool carrying,
                                  ControllerWorkspace* workspace, double* min_distance) const {
  SafeWorkspace& ws = safe_workspace(workspace);
  if (q.size() != n_arm_ || qdot.size() != n_arm_)
    throw InputError("SafeController::max_phi_at: expected " + std::to_string(n_arm_) + " joint positions and rates");
  models::Plant& plant = ws.plant();
  plant.set_state(q, qdot);
  const geometry::CollisionWorld& w =
      ws.scene->world(carrying ? geometry::CarryPhase::kHeld : geometry::CarryPhase::kResting);
  const std::vector<geometry::PairDistance> pairs = w.distances(w.link_poses(plant));
  if (min_distance) *min_distance = INFINITY;
  if (pairs.empty()) return -options_.min_distance * options_.min_distance;
  double m = -INFINITY;
  for (const geometry::PairDistance& d : pairs) {
    m = std::max(m, phi(d.distance, w.gradient(plant, d).dot(qdot)));
    if (min_distance) *min_distance = std::min(*min_distance, d.distance);
  }
  return m;
}

SafeSet SafeController::safe_set_at(const Eigen::VectorXd& q, const Eigen::VectorXd& qdot, bool carrying,
                                    ControllerWorkspace* workspace) const {
  SafeWorkspace& ws = safe_workspace(workspace);
  if (q.size() != n_arm_ || qdot.size() != n_arm_)
    throw InputError("SafeController::safe_set_at: expected " + std::to_string(n_arm_) + " joint positions and rates");
  models::Plant& plant = ws.plant();
  plant.set_state(q, qdot);
  return safe_set(plant, ws.scene->world(carrying ? geometry::CarryPhase::kHeld : geometry::CarryPhase::kResting));
}

ControllerOutput SafeController::compute(const models::Measurements& y, const PortValues& inputs,
                                         const Eigen::VectorXd& state, ControllerWorkspace* workspace) const {
  check_inputs(inputs);
  SafeWorkspace& ws = safe_workspace(workspace);
  PortValues inner_inputs = {{"q_desired", inputs.at("q_desired")}};
  if (const auto it = inputs.find("qdot_desired"); it != inputs.end()) inner_inputs["qdot_desired"] = it->second;
  ControllerOutput out = inner_.compute(y, inner_inputs, Eigen::VectorXd(), ws.inner.get());
  const Eigen::VectorXd tau0 = out.outputs.at("tau");
  models::Plant& plant = ws.plant();  // at the measured state (the inner law loaded it)
  const auto carry = inputs.find("carrying");
  const bool carrying = carry != inputs.end() && carry->second[0] > 0.5;
  const SafeSet set =
      safe_set(plant, ws.scene->world(carrying ? geometry::CarryPhase::kHeld : geometry::CarryPhase::kResting));
  SafetyTerms s;
  s.active = static_cast<int>(set.pairs.size());
  Eigen::VectorXd tau = tau0;
  if (s.active > 0) {
    const int m = s.active;
    Eigen::MatrixXd A(m + 2 * n_arm_, n_arm_);
    Eigen::VectorXd b(m + 2 * n_arm_);
    A.topRows(m) = set.rows;
    b.head(m) = set.bounds;
    A.middleRows(m, n_arm_) = Eigen::MatrixXd::Identity(n_arm_, n_arm_);
    A.bottomRows(n_arm_) = -Eigen::MatrixXd::Identity(n_arm_, n_arm_);
    b.segment(m, n_arm_) = effort_;
    b.tail(n_arm_) = effort_;
    const SmallQpResult qp = solve_small_qp(plant.mass_matrix(), tau0, A, b, 1e-9);
    s.status = qp.status != SmallQpResult::Status::kSolved ? 2 : qp.active.empty() ? 0 : 1;
    if (s.status == 1) tau = qp.x.cwiseMax(-effort_).cwiseMin(effort_);
  }
  out.outputs["tau"] = tau;
  out.outputs["safety_index"] = Eigen::VectorXd::Constant(1, set.max_phi);
  out.outputs["filter_status"] = Eigen::VectorXd::Constant(1, s.status);
  out.saturated.assign(static_cast<std::size_t>(n_arm_), false);
  for (int i = 0; i < n_arm_; ++i) out.saturated[static_cast<std::size_t>(i)] = std::abs(tau[i]) >= effort_[i] - 1e-9;
  out.next_state = state;
  return out;
}

namespace {

ControllerMaker make_safe(const TemplateArguments& a) {
  const ArmModel m = std::get<ArmModel>(a.model("model"));
  SafeControllerOptions o;
  o.min_distance = a.number("min_distance", o.min_distance);
  o.safety_gain = a.number("safety_gain", o.safety_gain);
  o.eta = a.number("eta", o.eta);
  o.margin = a.number("margin", o.margin);
  o.period = a.number("period", o.period);
  o.inner.joint_stiffness = a.vector("joint_stiffness", Eigen::VectorXd());
  o.inner.joint_damping = a.vector("joint_damping", Eigen::VectorXd());
  return [=] { return std::make_unique<SafeController>(m, o); };
}

}  // namespace

const TemplateInfo& SafeController::template_info() {
  static const TemplateInfo info = [] {
    TemplateInfo t;
    t.name = "SafeController";
    t.description =
        "Joint-space tracking (gravity and Coriolis compensation plus a joint PD towards q_desired) filtered by the "
        "safe set algorithm: per capsule-obstacle pair the safety index phi = min_distance^2 - d |d| - "
        "safety_gain * d_dot; while phi >= -margin the torque is projected, in the mass-matrix metric, onto "
        "{phi_dot <= -eta for every such pair} within the effort limits (below -margin, phi may rise at most to -margin within one control period). Outputs the torque, the largest phi and "
        "the filter status (0 inactive, 1 projected, 2 infeasible).";
    t.arguments = {{"model", "model", "", "", "the arm with the scene's obstacles (setup_arm_with_objects_model)"},
                   {"min_distance", "float", "", "0.03", "m, d_min"},
                   {"safety_gain", "float", "", "0.1", "k of phi, s m"},
                   {"eta", "float", "", "0.001", "m^2/s, the required decrease of phi on active pairs"},
                   {"margin", "float", "", "0.001", "m^2, pairs with phi >= -margin are constrained"},
                   {"period", "float", "", "0.001", "s, the control period (the one-tick limit below -margin)"},
                   {"joint_stiffness", "vector", "n_arm", "[]", "N m/rad of the tracking law (empty: inertia-scaled)"},
                   {"joint_damping", "vector", "n_arm", "[]", "N m s/rad of the tracking law (empty: inertia-scaled)"}};
    t.inputs = {{"q_desired", "n_arm", "joint positions to track"},
                {"qdot_desired", "n_arm", "joint velocities to track (zero when unwired)", true},
                {"carrying", "1", "1 while the gripper holds the scene's object (0 when unwired)", true}};
    t.outputs = {{"tau", "n_arm", "joint torques"},
                 {"safety_index", "1", "the largest phi over the pairs, m^2"},
                 {"filter_status", "1", "0 inactive, 1 projected, 2 infeasible (nominal torque passed on)"}};
    t.model_kind = "arm_with_objects";
    t.parameters = {{"safety_gain", "float", "", "0.1", "s m"}, {"eta", "float", "", "0.001", "m^2/s"},
                    {"margin", "float", "", "0.001", "m^2"}};
    t.obligations = {"interface", "safety_feasibility", "safety_invariance"};
    t.factory = ControllerFactory(make_safe);
    return t;
  }();
  return info;
}

}  // namespace mcv::controllers
