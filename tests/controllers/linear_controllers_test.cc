// LQRController against verify's solver; PIDController's integrator, derivative and anti-windup; model templates.

#include <gtest/gtest.h>

#include "controllers/linear_controllers.h"
#include "controllers/model_templates.h"
#include "core/error.h"
#include "verify/lqr.h"

namespace mcv::controllers {
namespace {

// A cart-pole-like unstable 4-state model.
LinearModel unstable_model() {
  Eigen::Matrix4d A;
  A << 0, 0, 1, 0, 0, 0, 0, 1, 0, 0.05, 0, 0, 0, 40.0, 0, 0;
  const Eigen::Vector4d B(0, 0, 0.5, 2.0);
  return setup_linear_model(Eigen::Vector4d(0.1, 0, 0, 0), Eigen::VectorXd::Constant(1, 0.2), A, B);
}

TEST(Lqr, GainIsVerifysContinuousSolution) {
  const LinearModel m = unstable_model();
  const Eigen::Matrix4d Q = Eigen::Vector4d(10, 100, 1, 1).asDiagonal();
  const Eigen::MatrixXd R = Eigen::MatrixXd::Constant(1, 1, 0.5);
  const LqrController lqr(m, Q, R);
  const verify::LqrResult ref = verify::lqr_continuous(m.A, m.B, Q, R);
  EXPECT_LT((lqr.K() - ref.K).norm(), 1e-12 * ref.K.norm());
  EXPECT_EQ(lqr.riccati().status, verify::RiccatiStatus::kSolved);
  EXPECT_LT(lqr.riccati().residual_rel, 1e-10);
  EXPECT_LT((m.A - m.B * lqr.K()).eigenvalues().real().maxCoeff(), 0.0);
  // u = u0 - K (x - x0), with the model's operating point by default.
  const Eigen::Vector4d x(0.3, -0.02, 0.1, 0.5);
  const ControllerOutput out = lqr.compute({}, {{"x", x}}, {}, nullptr);
  EXPECT_NEAR(out.outputs.at("u")[0], 0.2 - (ref.K * (x - m.x0))(0, 0), 1e-12);
  EXPECT_FALSE(out.any_saturated());
}

TEST(Lqr, DiscreteOptionIsTheDareOfTheZohModel) {
  const LinearModel m = unstable_model();
  const Eigen::Matrix4d Q = Eigen::Matrix4d::Identity();
  const Eigen::MatrixXd R = Eigen::MatrixXd::Identity(1, 1);
  const double T = 0.01;
  const LqrController lqr(m, Q, R, {}, {}, T);
  const verify::ZohDiscretization d = verify::discretize_zoh(m.A, m.B, T);
  const verify::LqrResult ref = verify::lqr_discrete(d.Ad, d.Bd, Q, R);
  EXPECT_LT((lqr.K() - ref.K).norm(), 1e-12 * ref.K.norm());
  EXPECT_LT((d.Ad - d.Bd * lqr.K()).eigenvalues().cwiseAbs().maxCoeff(), 1.0);
}

TEST(Lqr, BadArgumentsAndUnstabilizableModels) {
  const LinearModel m = unstable_model();
  EXPECT_THROW(LqrController(m, Eigen::Matrix3d::Identity(), Eigen::MatrixXd::Identity(1, 1)), InputError);
  EXPECT_THROW(LqrController(m, Eigen::Matrix4d::Identity(), -Eigen::MatrixXd::Identity(1, 1)), InputError);
  const LqrController ok(m, Eigen::Matrix4d::Identity(), Eigen::MatrixXd::Identity(1, 1));
  EXPECT_THROW(ok.compute({}, {{"x", Eigen::Vector3d::Zero()}}, {}, nullptr), InputError);
  EXPECT_THROW(ok.compute({}, {}, {}, nullptr), InputError);  // "x" not wired
  // An unstable mode the input cannot reach: no stabilizing solution.
  const LinearModel bad = setup_linear_model(Eigen::Vector2d::Zero(), Eigen::VectorXd::Zero(1),
                                             Eigen::Matrix2d(Eigen::Vector2d(1.0, -1.0).asDiagonal()),
                                             Eigen::Vector2d(0.0, 1.0));
  EXPECT_THROW(LqrController(bad, Eigen::Matrix2d::Identity(), Eigen::MatrixXd::Identity(1, 1)), NumericalError);
}

TEST(LinearModel, ShapesAreChecked) {
  EXPECT_THROW(setup_linear_model(Eigen::Vector2d::Zero(), Eigen::VectorXd::Zero(1), Eigen::Matrix2d::Zero(),
                                  Eigen::Vector3d::Zero()),
               InputError);
  EXPECT_THROW(setup_linear_model(Eigen::Vector3d::Zero(), Eigen::VectorXd::Zero(1), Eigen::Matrix2d::Zero(),
                                  Eigen::Vector2d::Zero()),
               InputError);
  const LinearModel m =
      setup_linear_model(Eigen::Vector2d::Zero(), Eigen::VectorXd::Zero(1), Eigen::Matrix2d::Zero(), Eigen::Vector2d(0, 1));
  EXPECT_EQ(m.C, Eigen::Matrix2d::Identity());
  EXPECT_EQ(m.D, Eigen::Vector2d::Zero());
  EXPECT_EQ(model_kind(Model(m)), "linear");
  EXPECT_EQ(model_kind(Model(setup_placeholder_model())), "placeholder");
  EXPECT_THROW(setup_arm_model("ur5"), InputError);
}

PidGains pid(double kp, double ki, double kd, double lo, double hi) {
  PidGains g;
  g.kp = Eigen::VectorXd::Constant(1, kp);
  g.ki = Eigen::VectorXd::Constant(1, ki);
  g.kd = Eigen::VectorXd::Constant(1, kd);
  g.u_min = Eigen::VectorXd::Constant(1, lo);
  g.u_max = Eigen::VectorXd::Constant(1, hi);
  return g;
}

models::Measurements at(double t) {
  models::Measurements y;
  y.time = t;
  return y;
}

TEST(Pid, IntegratesOverMeasuredTimeAndDifferencesTheError) {
  const PidController c(pid(2.0, 10.0, 0.5, -INFINITY, INFINITY));
  Eigen::VectorXd s = c.initial_state();
  const Eigen::VectorXd e1 = Eigen::VectorXd::Constant(1, 1.0), e2 = Eigen::VectorXd::Constant(1, 1.2);
  ControllerOutput o = c.compute(at(0.0), {{"error", e1}}, s, nullptr);
  EXPECT_DOUBLE_EQ(o.outputs.at("u")[0], 2.0);  // first call: no integration, no derivative
  o = c.compute(at(0.01), {{"error", e2}}, o.next_state, nullptr);
  // I = 1.2 * 0.01 (backward rectangle), de = (1.2 - 1.0) / 0.01.
  EXPECT_NEAR(o.outputs.at("u")[0], 2.0 * 1.2 + 10.0 * 0.012 + 0.5 * 20.0, 1e-12);
  // An explicit error_rate replaces the difference.
  o = c.compute(at(0.02), {{"error", e2}, {"error_rate", Eigen::VectorXd::Constant(1, -1.0)}}, o.next_state, nullptr);
  EXPECT_NEAR(o.outputs.at("u")[0], 2.0 * 1.2 + 10.0 * 0.024 - 0.5, 1e-12);
}

TEST(Pid, SaturationIsReportedAndTheIntegratorDoesNotWindUp) {
  const PidController c(pid(1.0, 100.0, 0.0, -1.0, 1.0));
  Eigen::VectorXd s = c.initial_state();
  const Eigen::VectorXd e = Eigen::VectorXd::Constant(1, 2.0);
  ControllerOutput o;
  for (int k = 0; k < 100; ++k) {
    o = c.compute(at(0.01 * k), {{"error", e}}, s, nullptr);
    s = o.next_state;
    EXPECT_DOUBLE_EQ(o.outputs.at("u")[0], 1.0);
    EXPECT_TRUE(o.saturated[0]);
  }
  EXPECT_DOUBLE_EQ(s[0], 0.0);  // frozen: kp e alone already saturates
  // When the error reverses, the output leaves the limit at once (no wound-up integral to unwind).
  o = c.compute(at(1.0), {{"error", Eigen::VectorXd::Constant(1, -0.2)}}, s, nullptr);
  EXPECT_LT(o.outputs.at("u")[0], 0.0);
  EXPECT_FALSE(o.saturated[0]);
}

TEST(Pid, BadGains) {
  PidGains g = pid(1, 0, 0, 1.0, -1.0);
  EXPECT_THROW(PidController{g}, InputError);
  g = pid(1, 0, 0, -1, 1);
  g.kd = Eigen::VectorXd::Zero(2);
  EXPECT_THROW(PidController{g}, InputError);
}

}  // namespace
}  // namespace mcv::controllers
