#pragma once
// Task-level controllers that need no robot model: LQRController (on a linear model) and PIDController.

#include <Eigen/Dense>

#include "controllers/controller.h"
#include "controllers/model_templates.h"
#include "verify/lqr.h"

namespace mcv::controllers {

// LQRController(model, Q, R, x0, u0): infinite-horizon LQR on the linear model x' = A (x - x0) + B (u - u0),
// solved by verify's Riccati solvers (verify/lqr.h).
// Continuous (default, discrete_period = 0): K from the CARE  A'X + XA - X B R^{-1} B'X + Q = 0, K = R^{-1} B'X.
// Discrete (discrete_period = T > 0): the model is discretized with zero-order hold at T (Ad, Bd) and K comes
// from the DARE of (Ad, Bd, Q, R): the optimal gain for a controller sampled every T.
// Law: u = u0 - K (x - x0). Sizes: Q n x n symmetric PSD, R m x m symmetric PD, x0 n, u0 m.
// Input port "x" (n, the task state); output port "u" (m). Stateless.
class LqrController final : public Controller {
 public:
  // x0 / u0 empty: the model's operating point. Throws mcv::InputError for bad shapes or Q, R not symmetric,
  // R not positive definite (messages from verify::solve_care, prefixed "LQRController: "), and
  // mcv::NumericalError when the Riccati equation has no stabilizing solution or the solve is inaccurate (the
  // message carries the solver's status and reason).
  LqrController(const LinearModel& model, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                const Eigen::VectorXd& x0 = Eigen::VectorXd(), const Eigen::VectorXd& u0 = Eigen::VectorXd(),
                double discrete_period = 0.0);

  static const TemplateInfo& template_info();
  const TemplateInfo& info() const override { return template_info(); }
  std::vector<ResolvedPort> input_ports() const override;
  std::vector<ResolvedPort> output_ports() const override;
  ControllerOutput compute(const models::Measurements& y, const PortValues& inputs, const Eigen::VectorXd& state,
                           ControllerWorkspace* workspace) const override;

  const LinearModel& model() const { return model_; }
  const Eigen::MatrixXd& K() const { return lqr_.K; }  // m x n
  const verify::RiccatiResult& riccati() const { return lqr_.riccati; }  // X, residuals, rcond, status
  const verify::LqrResult& lqr() const { return lqr_; }  // K, S, eig of the (model's) closed loop
  double discrete_period() const { return discrete_period_; }  // 0: continuous design
  const Eigen::MatrixXd& Q() const { return Q_; }
  const Eigen::MatrixXd& R() const { return R_; }
  const Eigen::VectorXd& x0() const { return x0_; }
  const Eigen::VectorXd& u0() const { return u0_; }

 private:
  LinearModel model_;
  Eigen::MatrixXd Q_, R_;
  Eigen::VectorXd x0_, u0_;
  double discrete_period_ = 0.0;
  verify::LqrResult lqr_;
};

// PIDController: per-channel PID with output limits and anti-windup by conditional integration.
//   u_i = clip(kp_i e_i + ki_i I_i + kd_i de_i, u_min_i, u_max_i),   I_i(t + dt) = I_i(t) + e_i dt,
// where the integrator of channel i is frozen on a call whose unclipped output is beyond a limit and whose error
// would drive it further beyond (so it never winds up). dt is the time since the previous call (from
// Measurements::time, kept in the state); the first call does not integrate.
// Inputs: "error" (n); "error_rate" (n, optional: when unwired, de is the backward difference of the error).
// Output "u" (n). State (2n + 2): [I (n), previous error (n), previous time, 1 if a previous call exists].
struct PidGains {
  Eigen::VectorXd kp, ki, kd;  // n each
  Eigen::VectorXd u_min, u_max;  // n each (may be -inf / +inf); u_min <= u_max
};

class PidController final : public Controller {
 public:
  // Throws mcv::InputError when the gain vectors differ in size, are empty, not finite (kp, ki, kd), or when
  // u_min > u_max for some channel.
  explicit PidController(const PidGains& gains);

  static const TemplateInfo& template_info();
  const TemplateInfo& info() const override { return template_info(); }
  std::vector<ResolvedPort> input_ports() const override;
  std::vector<ResolvedPort> output_ports() const override;
  Eigen::VectorXd initial_state() const override;
  ControllerOutput compute(const models::Measurements& y, const PortValues& inputs, const Eigen::VectorXd& state,
                           ControllerWorkspace* workspace) const override;

  int channels() const { return static_cast<int>(gains_.kp.size()); }
  const PidGains& gains() const { return gains_; }

 private:
  PidGains gains_;
};

}  // namespace mcv::controllers
