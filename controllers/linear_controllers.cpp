#include "controllers/linear_controllers.h"

#include <cmath>
#include <limits>

#include "core/error.h"

namespace mcv::controllers {
namespace {

ControllerMaker make_lqr(const TemplateArguments& a) {
  const LinearModel m = std::get<LinearModel>(a.model("model"));
  const Eigen::MatrixXd Q = a.matrix("Q"), R = a.matrix("R");
  // Empty x0 / u0: the model's operating point (see the constructor).
  const Eigen::VectorXd x0 = a.vector("x0", Eigen::VectorXd()), u0 = a.vector("u0", Eigen::VectorXd());
  const double T = a.number("discrete_period", 0.0);
  return [=] { return std::make_unique<LqrController>(m, Q, R, x0, u0, T); };
}

ControllerMaker make_pid(const TemplateArguments& a) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  PidGains g;
  g.kp = a.vector("kp");
  const Eigen::Index k = g.kp.size();
  g.ki = a.vector("ki", Eigen::VectorXd::Zero(k));
  g.kd = a.vector("kd", Eigen::VectorXd::Zero(k));
  g.u_min = a.vector("u_min", Eigen::VectorXd::Constant(k, -kInf));
  g.u_max = a.vector("u_max", Eigen::VectorXd::Constant(k, kInf));
  return [=] { return std::make_unique<PidController>(g); };
}

}  // namespace

// ---------------------------------------------------------------------------------------------------------------
// LQRController

LqrController::LqrController(const LinearModel& model, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                             const Eigen::VectorXd& x0, const Eigen::VectorXd& u0, double discrete_period)
    : model_(model),
      Q_(Q),
      R_(R),
      x0_(x0.size() == 0 ? model.x0 : x0),
      u0_(u0.size() == 0 ? model.u0 : u0),
      discrete_period_(discrete_period) {
  const int n = model_.n_states(), m = model_.n_inputs();
  require(Q_.rows() == n && Q_.cols() == n, "LQRController: Q is " + std::to_string(Q_.rows()) + " x " +
                                                std::to_string(Q_.cols()) + ", expected " + std::to_string(n) +
                                                " x " + std::to_string(n) + " (the model's state size)");
  require(R_.rows() == m && R_.cols() == m, "LQRController: R is " + std::to_string(R_.rows()) + " x " +
                                                std::to_string(R_.cols()) + ", expected " + std::to_string(m) +
                                                " x " + std::to_string(m) + " (the model's input size)");
  require(x0_.size() == n && x0_.allFinite(),
          "LQRController: x0 must have " + std::to_string(n) + " finite entries, found " +
              std::to_string(x0_.size()));
  require(u0_.size() == m && u0_.allFinite(),
          "LQRController: u0 must have " + std::to_string(m) + " finite entries, found " +
              std::to_string(u0_.size()));
  require(std::isfinite(discrete_period_) && discrete_period_ >= 0.0,
          "LQRController: discrete_period must be 0 (continuous) or a positive period in s, got " +
              std::to_string(discrete_period_));
  try {
    if (discrete_period_ > 0.0) {
      const verify::ZohDiscretization d = verify::discretize_zoh(model_.A, model_.B, discrete_period_);
      lqr_ = verify::lqr_discrete(d.Ad, d.Bd, Q_, R_);
    } else {
      lqr_ = verify::lqr_continuous(model_.A, model_.B, Q_, R_);
    }
  } catch (const InputError& e) {
    throw InputError(std::string("LQRController: ") + e.what());
  } catch (const NumericalError& e) {
    throw NumericalError(std::string("LQRController: ") + e.what());
  }
}

const TemplateInfo& LqrController::template_info() {
  static const TemplateInfo info = [] {
    TemplateInfo t;
    t.name = "LQRController";
    t.description =
        "Infinite-horizon continuous-time LQR on a linear model: u = u0 - K (x - x0), K = R^-1 B' X with X the "
        "stabilizing solution of A'X + XA - X B R^-1 B'X + Q = 0.";
    t.arguments = {{"model", "model", "", "", "a linear model (setup_linear_model)"},
                   {"Q", "matrix", "n x n", "", "state weight, symmetric positive semidefinite"},
                   {"R", "matrix", "m x m", "", "input weight, symmetric positive definite"},
                   {"x0", "vector", "n", "model.x0", "state set point"},
                   {"u0", "vector", "m", "model.u0", "input at the set point"},
                   {"discrete_period", "float", "", "0",
                    "0: continuous LQR; T > 0: discrete LQR of the zero-order-hold model at period T (s)"}};
    t.inputs = {{"x", "n", "task state, in the model's coordinates"}};
    t.outputs = {{"u", "m", "task control"}};
    t.model_kind = "linear";
    t.parameters = {{"Q", "matrix", "n x n", "", "state weight"}, {"R", "matrix", "m x m", "", "input weight"}};
    t.obligations = {"riccati", "model_stability", "plant_stability", "model_fidelity", "task_convergence",
                     "interface"};
    t.factory = ControllerFactory(make_lqr);
    return t;
  }();
  return info;
}

std::vector<ResolvedPort> LqrController::input_ports() const { return {{"x", model_.n_states(), false}}; }
std::vector<ResolvedPort> LqrController::output_ports() const { return {{"u", model_.n_inputs(), false}}; }

ControllerOutput LqrController::compute(const models::Measurements&, const PortValues& inputs,
                                        const Eigen::VectorXd& state, ControllerWorkspace*) const {
  check_inputs(inputs);
  ControllerOutput out;
  out.outputs["u"] = u0_ - lqr_.K * (inputs.at("x") - x0_);
  out.next_state = state;
  return out;
}

// ---------------------------------------------------------------------------------------------------------------
// PIDController

PidController::PidController(const PidGains& gains) : gains_(gains) {
  const Eigen::Index n = gains_.kp.size();
  require(n > 0, "PIDController: kp is empty, expected one gain per channel");
  const auto same = [&](const Eigen::VectorXd& v, const char* name) {
    require(v.size() == n, std::string("PIDController: ") + name + " has " + std::to_string(v.size()) +
                               " entries, expected " + std::to_string(n) + " (the size of kp)");
  };
  same(gains_.ki, "ki");
  same(gains_.kd, "kd");
  same(gains_.u_min, "u_min");
  same(gains_.u_max, "u_max");
  require(gains_.kp.allFinite() && gains_.ki.allFinite() && gains_.kd.allFinite(),
          "PIDController: kp, ki and kd must be finite");
  for (Eigen::Index i = 0; i < n; ++i) {
    require(!(gains_.u_min[i] > gains_.u_max[i]) && !std::isnan(gains_.u_min[i]) && !std::isnan(gains_.u_max[i]),
            "PIDController: channel " + std::to_string(i) + ": u_min " + std::to_string(gains_.u_min[i]) +
                " exceeds u_max " + std::to_string(gains_.u_max[i]));
  }
}

const TemplateInfo& PidController::template_info() {
  static const TemplateInfo info = [] {
    TemplateInfo t;
    t.name = "PIDController";
    t.description =
        "Per-channel PID: u = clip(kp e + ki int(e) + kd de/dt, u_min, u_max), with anti-windup by conditional "
        "integration (the integrator freezes while the output is clipped and the error pushes further out).";
    t.arguments = {{"kp", "vector", "n", "", "proportional gains"},
                   {"ki", "vector", "n", "zeros", "integral gains"},
                   {"kd", "vector", "n", "zeros", "derivative gains"},
                   {"u_min", "vector", "n", "-inf", "lower output limits"},
                   {"u_max", "vector", "n", "+inf", "upper output limits"}};
    t.inputs = {{"error", "n", "set point minus measurement"},
                {"error_rate", "n", "time derivative of the error (backward difference when unwired)", true}};
    t.outputs = {{"u", "n", "control, clipped to [u_min, u_max]"}};
    t.model_kind = "placeholder";
    t.parameters = {{"kp", "vector", "n", "", "proportional gains"},
                    {"ki", "vector", "n", "", "integral gains"},
                    {"kd", "vector", "n", "", "derivative gains"}};
    t.obligations = {"plant_stability", "task_convergence", "interface"};
    t.factory = ControllerFactory(make_pid);
    return t;
  }();
  return info;
}

std::vector<ResolvedPort> PidController::input_ports() const {
  return {{"error", channels(), false}, {"error_rate", channels(), true}};
}
std::vector<ResolvedPort> PidController::output_ports() const { return {{"u", channels(), false}}; }

Eigen::VectorXd PidController::initial_state() const { return Eigen::VectorXd::Zero(2 * channels() + 2); }

ControllerOutput PidController::compute(const models::Measurements& y, const PortValues& inputs,
                                        const Eigen::VectorXd& state, ControllerWorkspace*) const {
  check_inputs(inputs);
  const int n = channels();
  require(state.size() == 2 * n + 2, "PIDController: state has " + std::to_string(state.size()) +
                                         " entries, expected " + std::to_string(2 * n + 2));
  const Eigen::VectorXd& e = inputs.at("error");
  const bool has_previous = state[2 * n + 1] != 0.0;
  const double dt = has_previous ? y.time - state[2 * n] : 0.0;
  require(dt >= 0.0, "PIDController: measurement time went backwards");
  Eigen::VectorXd integral = state.head(n);
  if (dt > 0.0) integral += e * dt;  // tentatively integrate; undone per channel below if it winds up

  Eigen::VectorXd rate;
  if (const auto it = inputs.find("error_rate"); it != inputs.end()) {
    rate = it->second;
  } else {
    rate = dt > 0.0 ? Eigen::VectorXd((e - state.segment(n, n)) / dt) : Eigen::VectorXd::Zero(n);
  }

  ControllerOutput out;
  Eigen::VectorXd u(n);
  out.saturated.assign(n, false);
  for (int i = 0; i < n; ++i) {
    double raw = gains_.kp[i] * e[i] + gains_.ki[i] * integral[i] + gains_.kd[i] * rate[i];
    const bool above = raw > gains_.u_max[i], below = raw < gains_.u_min[i];
    if ((above && gains_.ki[i] * e[i] > 0.0) || (below && gains_.ki[i] * e[i] < 0.0)) {
      integral[i] = state[i];  // conditional integration: do not wind up further
      raw = gains_.kp[i] * e[i] + gains_.ki[i] * integral[i] + gains_.kd[i] * rate[i];
    }
    u[i] = std::min(std::max(raw, gains_.u_min[i]), gains_.u_max[i]);
    out.saturated[i] = u[i] != raw;
  }
  out.outputs["u"] = u;
  out.next_state.resize(2 * n + 2);
  out.next_state << integral, e, y.time, 1.0;
  return out;
}

}  // namespace mcv::controllers
