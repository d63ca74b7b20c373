#include "controllers/trajectory_mpc.h"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>

#include <chrono>
#include <cstdlib>
#include <cmath>
#include <mutex>

#include "core/error.h"
#include "geometry/scene_collision.h"
#include "models/spatial.h"

namespace mcv::controllers {

// Per-worker scratch: the model plant and the collision geometry of its scene.
class TrajectoryMpcWorkspace final : public ControllerWorkspace {
 public:
  explicit TrajectoryMpcWorkspace(std::unique_ptr<models::Plant> p)
      : plant(std::move(p)), scene(std::make_unique<geometry::SceneCollision>(*plant)) {}
  std::unique_ptr<models::Plant> plant;
  std::unique_ptr<geometry::SceneCollision> scene;
};

namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;
constexpr double kInfinity = 2e19;  // Ipopt's "no bound"
// Added to the Gauss-Newton Hessian's diagonal (objective units per rad^2): the redundant arm's null-space
// directions have only the smoothness term's small low-frequency curvature, and undamped Newton steps there are
// radians long. It shapes the steps only; the solution's conditions use the exact gradients.
constexpr double kHessianDamping = 1.0;

std::mutex& ipopt_mutex() {
  static std::mutex m;
  return m;
}

// Goal cost and collision distances of one knot, with their gradients (n_arm).
struct KnotTerms {
  double goal = 0.0;
  Eigen::VectorXd goal_gradient;
  Eigen::VectorXd distance;   // one per constrained capsule
  Eigen::MatrixXd distance_gradient;  // rows: pairs
  Eigen::MatrixXd goal_hessian;       // Gauss-Newton: Jp' Jp + rotation_weight Jw' Jw (n_arm x n_arm)
};

class MpcProblem final : public Ipopt::TNLP {
 public:
  MpcProblem(const TrajectoryMpcOptions& o, const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
             const Eigen::VectorXd& max_step, const Eigen::VectorXd& start, const Vector6d& target,
             const geometry::CollisionWorld& world, models::Plant& plant, const Eigen::MatrixXd& guess)
      : o_(o), lower_(lower), upper_(upper), step_(max_step), start_(start), world_(world), plant_(plant),
        guess_(guess), n_(static_cast<int>(start.size())), N_(o.num_steps) {
    const Eigen::Isometry3d X = models::transform_from_pose(target);
    p_goal_ = X.translation();
    R_goal_ = X.linear();
    for (std::size_t c = 0; c < world.capsules().size(); ++c)
      for (std::size_t j = 0; j < world.obstacles().size(); ++j)
        if (!world.exempted(static_cast<int>(c), static_cast<int>(j))) pairs_.emplace_back(c, j);
    C_ = static_cast<int>(pairs_.size());
  }

  Plan result;

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = N_ * n_;
    m = N_ * n_ + N_ * C_;
    nnz_jac = n_ + (N_ - 1) * 2 * n_ + N_ * C_ * n_;
    nnz_h = 0;
    for (int a = 0; a < N_; ++a)
      for (int b = std::max(0, a - 2); b <= a; ++b) nnz_h += a == b ? n_ * (n_ + 1) / 2 : n_ * n_;
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Ipopt::Index, Ipopt::Number* xl, Ipopt::Number* xu, Ipopt::Index, Ipopt::Number* gl,
                       Ipopt::Number* gu) override {
    for (int k = 0; k < N_; ++k)
      for (int i = 0; i < n_; ++i) {
        xl[k * n_ + i] = std::isfinite(lower_[i]) ? lower_[i] : -kInfinity;
        xu[k * n_ + i] = std::isfinite(upper_[i]) ? upper_[i] : kInfinity;
        gl[k * n_ + i] = -step_[i];
        gu[k * n_ + i] = step_[i];
      }
    for (int r = 0; r < N_ * C_; ++r) {
      gl[N_ * n_ + r] = o_.min_distance + o_.margin;
      gu[N_ * n_ + r] = kInfinity;
    }
    return true;
  }

  bool get_starting_point(Ipopt::Index, bool, Ipopt::Number* x, bool, Ipopt::Number*, Ipopt::Number*, Ipopt::Index,
                          bool, Ipopt::Number*) override {
    for (int k = 0; k < N_; ++k)
      for (int i = 0; i < n_; ++i) {
        const double v = guess_.rows() == N_ + 1 ? guess_(k + 1, i) : start_[i];
        x[k * n_ + i] = std::clamp(v, lower_[i], upper_[i]);
      }
    return true;
  }

  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool new_x, Ipopt::Number& f) override {
    update(x, new_x);
    f = 0.0;
    for (int k = 0; k < N_; ++k) f += goal_weight(k) * knots_[k].goal;
    for (int k = 0; k <= N_; ++k) f += o_.smoothness_weight * smooth_residual(k).squaredNorm();
    return std::isfinite(f);
  }

  bool eval_grad_f(Ipopt::Index, const Ipopt::Number* x, bool new_x, Ipopt::Number* g) override {
    update(x, new_x);
    Eigen::Map<Eigen::VectorXd> grad(g, N_ * n_);
    grad.setZero();
    for (int k = 0; k < N_; ++k) grad.segment(k * n_, n_) += goal_weight(k) * knots_[k].goal_gradient;
    // Residual k involves q_{k+1} - 2 q_k + q_{k-1} (k = 1..N-1), q_1 - q_0 (k = 0), q_N - q_{N-1} (k = N).
    for (int k = 0; k <= N_; ++k) {
      const Eigen::VectorXd r = 2.0 * o_.smoothness_weight * smooth_residual(k);
      for (const auto& [knot, coefficient] : smooth_terms(k))
        if (knot >= 1) grad.segment((knot - 1) * n_, n_) += coefficient * r;
    }
    return grad.allFinite();
  }

  bool eval_g(Ipopt::Index, const Ipopt::Number* x, bool new_x, Ipopt::Index, Ipopt::Number* g) override {
    update(x, new_x);
    for (int k = 0; k < N_; ++k)
      for (int i = 0; i < n_; ++i) g[k * n_ + i] = q(k + 1)[i] - q(k)[i];
    for (int k = 0; k < N_; ++k)
      for (int c = 0; c < C_; ++c) g[N_ * n_ + k * C_ + c] = knots_[k].distance[c];
    return true;
  }

  bool eval_jac_g(Ipopt::Index, const Ipopt::Number* x, bool new_x, Ipopt::Index, Ipopt::Index, Ipopt::Index* row,
                  Ipopt::Index* col, Ipopt::Number* v) override {
    if (v == nullptr) {
      int e = 0;
      for (int k = 0; k < N_; ++k)
        for (int i = 0; i < n_; ++i) {
          row[e] = k * n_ + i, col[e++] = k * n_ + i;                        // + q_{k+1}
          if (k > 0) row[e] = k * n_ + i, col[e++] = (k - 1) * n_ + i;       // - q_k
        }
      for (int k = 0; k < N_; ++k)
        for (int c = 0; c < C_; ++c)
          for (int i = 0; i < n_; ++i) row[e] = N_ * n_ + k * C_ + c, col[e++] = k * n_ + i;
      return true;
    }
    update(x, new_x);
    int e = 0;
    for (int k = 0; k < N_; ++k)
      for (int i = 0; i < n_; ++i) {
        v[e++] = 1.0;
        if (k > 0) v[e++] = -1.0;
      }
    for (int k = 0; k < N_; ++k)
      for (int c = 0; c < C_; ++c)
        for (int i = 0; i < n_; ++i) v[e++] = knots_[k].distance_gradient(c, i);
    return true;
  }

  // The objective's Gauss-Newton Hessian (the constraints' curvature left out): per knot the goal's
  // Jp' Jp + rotation_weight Jw' Jw (3 - tr(R*' R) ~ angle^2 near the target), and the smoothness term's exact
  // constant Hessian, which couples knots up to two apart. Lower triangle, knot-blocked.
  bool eval_h(Ipopt::Index, const Ipopt::Number* x, bool new_x, Ipopt::Number obj_factor, Ipopt::Index,
              const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Index* row, Ipopt::Index* col,
              Ipopt::Number* v) override {
    if (v == nullptr) {
      int e = 0;
      for (int a = 0; a < N_; ++a)
        for (int b = std::max(0, a - 2); b <= a; ++b)
          for (int i = 0; i < n_; ++i)
            for (int j = 0; j < (a == b ? i + 1 : n_); ++j) row[e] = a * n_ + i, col[e++] = b * n_ + j;
      return true;
    }
    update(x, new_x);
    int e = 0;
    for (int a = 0; a < N_; ++a)
      for (int b = std::max(0, a - 2); b <= a; ++b) {
        // Knots a + 1 and b + 1: smoothness coefficient sum over the residuals that contain both.
        double s = 0.0;
        for (int k = 0; k <= N_; ++k) {
          double ca = 0.0, cb = 0.0;
          for (const auto& [knot, coefficient] : smooth_terms(k)) {
            if (knot == a + 1) ca += coefficient;
            if (knot == b + 1) cb += coefficient;
          }
          s += ca * cb;
        }
        s *= 2.0 * o_.smoothness_weight;
        for (int i = 0; i < n_; ++i)
          for (int j = 0; j < (a == b ? i + 1 : n_); ++j) {
            double h = i == j ? s + (a == b ? kHessianDamping : 0.0) : 0.0;
            if (a == b) h += goal_weight(a) * knots_[a].goal_hessian(i, j);
            v[e++] = obj_factor * h;
          }
      }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index, const Ipopt::Number* x, const Ipopt::Number*,
                         const Ipopt::Number*, Ipopt::Index, const Ipopt::Number*, const Ipopt::Number*,
                         Ipopt::Number obj, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    update(x, true);
    result.knots.resize(N_ + 1, n_);
    for (int k = 0; k <= N_; ++k) result.knots.row(k) = q(k).transpose();
    result.objective = obj;
    result.min_knot_distance = INFINITY;
    for (const KnotTerms& t : knots_)
      if (t.distance.size() > 0) result.min_knot_distance = std::min(result.min_knot_distance, t.distance.minCoeff());
  }

 private:
  // Knot k + 1's goal weight: the last knot's times terminal_weight.
  double goal_weight(int k) const { return o_.goal_weight * (k + 1 == N_ ? o_.terminal_weight : 1.0); }

  Eigen::VectorXd q(int k) const { return k == 0 ? start_ : Eigen::VectorXd(x_.segment((k - 1) * n_, n_)); }

  std::vector<std::pair<int, double>> smooth_terms(int k) const {
    if (k == 0) return {{1, 1.0}, {0, -1.0}};
    if (k == N_) return {{N_, 1.0}, {N_ - 1, -1.0}};
    return {{k + 1, 1.0}, {k, -2.0}, {k - 1, 1.0}};
  }
  Eigen::VectorXd smooth_residual(int k) const {
    Eigen::VectorXd r = Eigen::VectorXd::Zero(n_);
    for (const auto& [knot, coefficient] : smooth_terms(k)) r += coefficient * q(knot);
    return r;
  }

  void update(const Ipopt::Number* x, bool new_x) {
    const Eigen::Map<const Eigen::VectorXd> xv(x, N_ * n_);
    if (!new_x && x_.size() == xv.size() && x_ == xv) return;
    x_ = xv;
    knots_.resize(N_);
    for (int k = 0; k < N_; ++k) knots_[k] = evaluate(q(k + 1));
  }

  KnotTerms evaluate(const Eigen::VectorXd& qk) {
    Eigen::VectorXd full = Eigen::VectorXd::Zero(plant_.nq());
    full.head(n_) = qk;
    plant_.set_q(full);
    KnotTerms t;
    // Goal: the controlled frame's pose error and its exact gradient.
    const Eigen::Isometry3d X_ee = models::transform_from_pose(plant_.ee_pose());
    const Eigen::MatrixXd J = plant_.ee_jacobian().leftCols(n_);
    const Eigen::Vector3d p = X_ee * o_.tool_offset, r = p - X_ee.translation();
    Eigen::Matrix3d rx;
    rx << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
    const Eigen::MatrixXd Jp = J.bottomRows(3) - rx * J.topRows(3);
    const Eigen::Matrix3d M = X_ee.linear() * R_goal_.transpose();
    const Eigen::Vector3d g(M(1, 2) - M(2, 1), M(2, 0) - M(0, 2), M(0, 1) - M(1, 0));
    t.goal = 0.5 * (p - p_goal_).squaredNorm() + 0.5 * o_.rotation_weight * (3.0 - M.trace());
    t.goal_gradient = Jp.transpose() * (p - p_goal_) - 0.5 * o_.rotation_weight * J.topRows(3).transpose() * g;
    t.goal_hessian = Jp.transpose() * Jp + o_.rotation_weight * J.topRows(3).transpose() * J.topRows(3);
    // Collision: every pair that is not exempt (distances() returns exactly those, in pairs_ order).
    t.distance.resize(C_);
    t.distance_gradient.resize(C_, n_);
    if (C_ == 0) return t;
    const std::vector<geometry::PairDistance> all = world_.distances(world_.link_poses(plant_));
    for (int c = 0; c < C_; ++c) {
      t.distance[c] = all[static_cast<std::size_t>(c)].distance;
      t.distance_gradient.row(c) = world_.gradient(plant_, all[static_cast<std::size_t>(c)]).head(n_);
    }
    return t;
  }

  const TrajectoryMpcOptions& o_;
  Eigen::VectorXd lower_, upper_, step_, start_;
  const geometry::CollisionWorld& world_;
  models::Plant& plant_;
  Eigen::MatrixXd guess_;
  int n_, N_, C_ = 0;
  std::vector<std::pair<std::size_t, std::size_t>> pairs_;  // (capsule, obstacle), the constrained pairs
  Eigen::Vector3d p_goal_;
  Eigen::Matrix3d R_goal_;
  Eigen::VectorXd x_;
  std::vector<KnotTerms> knots_;
};

PlanStatus plan_status(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded:
    case Ipopt::Solved_To_Acceptable_Level: return PlanStatus::kSolved;
    case Ipopt::Infeasible_Problem_Detected: return PlanStatus::kInfeasible;
    case Ipopt::Maximum_Iterations_Exceeded: return PlanStatus::kIterationLimit;
    default: return PlanStatus::kFailed;
  }
}

TrajectoryMpcWorkspace& mpc_workspace(ControllerWorkspace* ws) {
  auto* w = dynamic_cast<TrajectoryMpcWorkspace*>(ws);
  if (w == nullptr)
    throw InputError("KinematicTrajectoryModelPredictiveController: expected its own workspace (make_workspace())");
  return *w;
}

// State layout (see the header).
constexpr int kTime = 0, kStatus = 1, kCarrying = 2, kTarget = 3, kKnots = 9;

}  // namespace

const char* to_string(PlanStatus s) {
  switch (s) {
    case PlanStatus::kSolved: return "solved";
    case PlanStatus::kInfeasible: return "infeasible";
    case PlanStatus::kIterationLimit: return "iteration_limit";
    case PlanStatus::kFailed: return "failed";
  }
  return "?";
}

KinematicTrajectoryMpc::KinematicTrajectoryMpc(const ArmModel& model, const TrajectoryMpcOptions& o)
    : model_(model), options_(o) {
  const std::string who = "KinematicTrajectoryModelPredictiveController: ";
  if (!(std::isfinite(o.resolve_period) && o.resolve_period > 0.0))
    throw InputError(who + "resolve_period must be a positive number of seconds");
  if (o.num_steps < 1 || o.num_steps > 200) throw InputError(who + "num_steps must be in [1, 200]");
  if (!(o.min_distance >= 0.0 && o.margin >= 0.0 && std::isfinite(o.min_distance + o.margin)))
    throw InputError(who + "min_distance and margin must be non-negative");
  if (!(o.velocity_fraction > 0.0 && o.velocity_fraction <= 1.0))
    throw InputError(who + "velocity_fraction must be in (0, 1]");
  if (!(o.goal_weight >= 0.0 && o.terminal_weight >= 0.0 && o.rotation_weight >= 0.0 && o.smoothness_weight >= 0.0) || !o.tool_offset.allFinite())
    throw InputError(who + "weights must be non-negative and tool_offset finite");
  if (o.max_iterations < 1) throw InputError(who + "max_iterations must be positive");
  const std::unique_ptr<models::Plant> plant = model_.make_plant();
  n_arm_ = plant->n_arm();
  lower_.resize(n_arm_);
  upper_.resize(n_arm_);
  max_step_.resize(n_arm_);
  const double dt = o.resolve_period / o.num_steps;
  for (int i = 0; i < n_arm_; ++i) {
    const models::JointInfo& j = plant->joints()[static_cast<std::size_t>(i)];
    lower_[i] = j.lower + kLimitInset;
    upper_[i] = j.upper - kLimitInset;
    max_step_[i] = o.velocity_fraction * j.velocity_limit * dt;
  }
}

std::vector<ResolvedPort> KinematicTrajectoryMpc::input_ports() const {
  return {{"target_pose", 6, false}, {"carrying", 1, true}};
}

std::vector<ResolvedPort> KinematicTrajectoryMpc::output_ports() const {
  return {{"q_desired", n_arm_, false}, {"qdot_desired", n_arm_, false}, {"solve_status", 1, false}};
}

Eigen::VectorXd KinematicTrajectoryMpc::initial_state() const {
  Eigen::VectorXd s = Eigen::VectorXd::Zero(kKnots + (options_.num_steps + 1) * n_arm_);
  s[kTime] = -INFINITY;
  return s;
}

std::unique_ptr<ControllerWorkspace> KinematicTrajectoryMpc::make_workspace() const {
  return std::make_unique<TrajectoryMpcWorkspace>(model_.make_plant());
}

Plan KinematicTrajectoryMpc::solve(const Eigen::VectorXd& start, const Vector6d& target, bool carrying,
                                   const Eigen::MatrixXd& guess, ControllerWorkspace* workspace) const {
  TrajectoryMpcWorkspace& ws = mpc_workspace(workspace);
  require(start.size() == n_arm_ && start.allFinite() && target.allFinite(),
          "KinematicTrajectoryMpc::solve: expected a finite start (n_arm) and target (6)");
  const geometry::CollisionWorld& world =
      ws.scene->world(carrying ? geometry::CarryPhase::kHeld : geometry::CarryPhase::kResting);
  ws.plant->set_qdot(Eigen::VectorXd::Zero(ws.plant->nq()));
  const auto t0 = std::chrono::steady_clock::now();
  Ipopt::SmartPtr<MpcProblem> problem =
      new MpcProblem(options_, lower_, upper_, max_step_, start, target, world, *ws.plant, guess);
  Ipopt::ApplicationReturnStatus status;
  {
    const std::lock_guard<std::mutex> lock(ipopt_mutex());
    Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
    app->Options()->SetIntegerValue("print_level", std::getenv("MCV_MPC_DEBUG") ? 5 : 0);
    app->Options()->SetStringValue("sb", "yes");
    app->Options()->SetIntegerValue("max_iter", options_.max_iterations);
    // FCL's distances carry ~1e-6 of noise and their gradients jump where a closest feature switches: besides
    // the optimality tolerance, stop at the acceptable level when the objective has settled (three iterations
    // with relative change < 1e-6).
    app->Options()->SetNumericValue("tol", 1e-3);
    app->Options()->SetNumericValue("acceptable_tol", 1e-1);
    app->Options()->SetIntegerValue("acceptable_iter", 3);
    app->Options()->SetNumericValue("acceptable_obj_change_tol", 1e-6);
    app->Options()->SetStringValue("mu_strategy", "adaptive");
    app->Options()->SetNumericValue("constr_viol_tol", 1e-6);
    app->Options()->SetNumericValue("bound_push", 1e-6);
    app->Options()->SetNumericValue("bound_frac", 1e-6);
    if (app->Initialize("") != Ipopt::Solve_Succeeded) throw NumericalError("Ipopt failed to initialise");
    status = app->OptimizeTNLP(Ipopt::GetRawPtr(problem));
    problem->result.iterations =
        IsValid(app->Statistics()) ? static_cast<int>(app->Statistics()->IterationCount()) : 0;
  }
  Plan plan = problem->result;
  plan.status = plan_status(status);
  if (plan.knots.rows() != options_.num_steps + 1) plan.status = PlanStatus::kFailed;
  plan.solve_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return plan;
}

KinematicTrajectoryMpc::NlpValues KinematicTrajectoryMpc::evaluate_nlp(const Eigen::VectorXd& start,
                                                                      const Vector6d& target, bool carrying,
                                                                      const Eigen::VectorXd& x,
                                                                      ControllerWorkspace* workspace) const {
  TrajectoryMpcWorkspace& ws = mpc_workspace(workspace);
  const geometry::CollisionWorld& world =
      ws.scene->world(carrying ? geometry::CarryPhase::kHeld : geometry::CarryPhase::kResting);
  ws.plant->set_qdot(Eigen::VectorXd::Zero(ws.plant->nq()));
  Ipopt::SmartPtr<MpcProblem> p =
      new MpcProblem(options_, lower_, upper_, max_step_, start, target, world, *ws.plant, Eigen::MatrixXd());
  Ipopt::Index n = 0, m = 0, nnz = 0, nnz_h = 0;
  Ipopt::TNLP::IndexStyleEnum style;
  p->get_nlp_info(n, m, nnz, nnz_h, style);
  require(x.size() == n, "KinematicTrajectoryMpc::evaluate_nlp: expected x of N n_arm entries");
  NlpValues v;
  v.gradient.resize(n);
  v.g.resize(m);
  p->eval_f(n, x.data(), true, v.f);
  p->eval_grad_f(n, x.data(), false, v.gradient.data());
  p->eval_g(n, x.data(), false, m, v.g.data());
  std::vector<Ipopt::Index> row(static_cast<std::size_t>(nnz)), col(static_cast<std::size_t>(nnz));
  std::vector<double> values(static_cast<std::size_t>(nnz));
  p->eval_jac_g(n, x.data(), false, m, nnz, row.data(), col.data(), nullptr);
  p->eval_jac_g(n, x.data(), false, m, nnz, nullptr, nullptr, values.data());
  v.jacobian = Eigen::MatrixXd::Zero(m, n);
  for (std::size_t e = 0; e < values.size(); ++e) v.jacobian(row[e], col[e]) += values[e];
  return v;
}

ControllerOutput KinematicTrajectoryMpc::compute(const models::Measurements& y, const PortValues& inputs,
                                                 const Eigen::VectorXd& state, ControllerWorkspace* ws) const {
  check_inputs(inputs);
  const int N = options_.num_steps, n = n_arm_;
  require(state.size() == kKnots + (N + 1) * n, "KinematicTrajectoryModelPredictiveController: bad state size");
  require(y.arm_position.size() == n, "KinematicTrajectoryModelPredictiveController: expected the arm position");
  const double dt = options_.resolve_period / N;
  const Vector6d target = inputs.at("target_pose");
  const auto carry_it = inputs.find("carrying");
  const double carrying = carry_it != inputs.end() && carry_it->second[0] > 0.5 ? 1.0 : 0.0;
  Eigen::VectorXd next = state;
  auto knots_of = [&](const Eigen::VectorXd& s) {
    return Eigen::Map<const Eigen::Matrix<double, -1, -1, Eigen::RowMajor>>(s.data() + kKnots, N + 1, n);
  };
  auto reference = [&](const Eigen::VectorXd& s, double t, Eigen::VectorXd& qd, Eigen::VectorXd& vd) {
    const auto K = knots_of(s);
    const double u = std::max(0.0, (t - s[kTime]) / dt);
    const int k = static_cast<int>(std::floor(u));
    if (k >= N) {
      qd = K.row(N).transpose();
      vd = Eigen::VectorXd::Zero(n);
      return;
    }
    vd = (K.row(k + 1) - K.row(k)).transpose() / dt;
    qd = K.row(k).transpose() + (u - k) * dt * vd;
  };
  const bool have = std::isfinite(state[kTime]);
  const bool due = !have || y.time >= state[kTime] + options_.resolve_period - 1e-9 ||
                   (target - state.segment<6>(kTarget)).cwiseAbs().maxCoeff() > 1e-9 || carrying != state[kCarrying];
  if (due) {
    Eigen::VectorXd start = y.arm_position, qd, vd;
    Eigen::MatrixXd guess;
    if (have) {
      reference(state, y.time, qd, vd);
      if ((qd - y.arm_position).cwiseAbs().maxCoeff() <= kReplanTrackingTolerance) start = qd;
      guess.resize(N + 1, n);  // the last plan shifted to the new start time
      for (int k = 0; k <= N; ++k) {
        Eigen::VectorXd qk, vk;
        reference(state, y.time + k * dt, qk, vk);
        guess.row(k) = qk.transpose();
      }
    }
    const Plan plan = solve(start, target, carrying > 0.5, guess, ws);
    next[kTime] = y.time;
    next[kStatus] = static_cast<double>(plan.status);
    next[kCarrying] = carrying;
    next.segment<6>(kTarget) = target;
    Eigen::Map<Eigen::Matrix<double, -1, -1, Eigen::RowMajor>> K(next.data() + kKnots, N + 1, n);
    if (plan.status == PlanStatus::kSolved) K = plan.knots;
    else K = start.transpose().replicate(N + 1, 1);  // hold the start
  }
  ControllerOutput out;
  Eigen::VectorXd qd, vd;
  reference(next, y.time, qd, vd);
  out.outputs["q_desired"] = qd;
  out.outputs["qdot_desired"] = vd;
  out.outputs["solve_status"] = Eigen::VectorXd::Constant(1, next[kStatus]);
  out.next_state = next;
  return out;
}

namespace {

ControllerMaker make_mpc(const TemplateArguments& a) {
  const ArmModel m = std::get<ArmModel>(a.model("model"));
  TrajectoryMpcOptions o;
  const Eigen::VectorXd tool = a.vector("tool_offset", Eigen::VectorXd::Zero(3));
  require(tool.size() == 3, a.template_name() + ": argument \"tool_offset\" has " + std::to_string(tool.size()) +
                                " entries, expected 3");
  o.tool_offset = tool;
  o.resolve_period = a.number("resolve_period", o.resolve_period);
  const double steps = a.number("num_steps", o.num_steps);
  require(steps == std::floor(steps) && steps >= 1 && steps <= 200,
          a.template_name() + ": argument \"num_steps\" must be an integer in [1, 200]");
  o.num_steps = static_cast<int>(steps);
  o.min_distance = a.number("min_distance", o.min_distance);
  o.margin = a.number("margin", o.margin);
  o.velocity_fraction = a.number("velocity_fraction", o.velocity_fraction);
  o.goal_weight = a.number("goal_weight", o.goal_weight);
  o.terminal_weight = a.number("terminal_weight", o.terminal_weight);
  o.smoothness_weight = a.number("smoothness_weight", o.smoothness_weight);
  return [=] { return std::make_unique<KinematicTrajectoryMpc>(m, o); };
}

}  // namespace

const TemplateInfo& KinematicTrajectoryMpc::template_info() {
  static const TemplateInfo info = [] {
    TemplateInfo t;
    t.name = "KinematicTrajectoryModelPredictiveController";
    t.description =
        "Joint-space waypoints to a target pose of a frame on the end effector, planned by Ipopt with exact "
        "gradients around the scene's obstacles (every link capsule, and the carried object while carrying, at "
        "least min_distance + margin from every obstacle at the knots) within the joint position limits and a "
        "fraction of the velocity limits, re-planned every resolve_period (warm-started from the last plan) and "
        "whenever the target changes; outputs the plan interpolated at the current time and the solve status "
        "(0 solved, 1 infeasible, 2 iteration limit, 3 failed; an unsolved plan holds the start). The knots only: "
        "the path between them must be kept clear by the tracking controller.";
    t.arguments = {
        {"model", "model", "", "", "the arm with the scene's objects (setup_arm_with_objects_model)"},
        {"tool_offset", "vector", "3", "[0, 0, 0]", "the controlled frame on the end-effector frame, m"},
        {"resolve_period", "float", "", "3.0", "s between re-plans; the plan spans it"},
        {"num_steps", "int", "", "20", "knots per plan"},
        {"min_distance", "float", "", "0.03", "m, d_min"},
        {"margin", "float", "", "0.01", "m added to d_min at the knots"},
        {"velocity_fraction", "float", "", "0.5", "of the URDF joint velocity limits"},
        {"goal_weight", "float", "", "10", "weight of the target pose cost at every knot"},
        {"terminal_weight", "float", "", "100", "factor on the goal weight at the last knot"},
        {"smoothness_weight", "float", "", "1", "weight of the squared joint steps and their differences"}};
    t.inputs = {{"target_pose", "6", "[roll, pitch, yaw, x, y, z] target of the controlled frame"},
                {"carrying", "1", "1 while the gripper holds the scene's object (0 when unwired)", true}};
    t.outputs = {{"q_desired", "n_arm", "joint positions of the plan now"},
                 {"qdot_desired", "n_arm", "joint velocities of the plan now"},
                 {"solve_status", "1", "the last solve: 0 solved, 1 infeasible, 2 iteration limit, 3 failed"}};
    t.model_kind = "arm | arm_with_objects";
    t.parameters = {{"resolve_period", "float", "", "3.0", "s"},
                    {"margin", "float", "", "0.01", "m"},
                    {"velocity_fraction", "float", "", "0.5", ""}};
    t.obligations = {"interface"};
    t.factory = ControllerFactory(make_mpc);
    return t;
  }();
  return info;
}

}  // namespace mcv::controllers
