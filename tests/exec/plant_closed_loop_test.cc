// plant_stability from the real sampled-data closed loop (issue 4): the control systems the executor runs, on
// the real Simbody plant, linearized at the equilibrium by verify's engine; the verdicts must agree with what the
// executor observes.
//   (a) balance hand design (LQR on the cart + arm-inertia model, PoseForceController): certified, and the
//       executor's response to a 1e-3 rad pole perturbation follows Phi_lin^k;
//   (b) the Gen3 wrist PD (Kp = 20, Kd = 5 on joint 7) at 1 kHz: continuous spectrum stable, sampled-data
//       spectral radius > 1 (refuted), and the executor's perturbation grows by the predicted factor per tick;
//   (c) the cart-only balance model (0.1 kg): refuted.

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <memory>

#include "controllers/arm_controllers.h"
#include "controllers/linear_controllers.h"
#include "core/error.h"
#include "exec/executor.h"
#include "exec/plant_closed_loop.h"
#include "exec/reference_designs.h"
#include "exec/task_spec.h"
#include "verify/linearize.h"
#include "verify/obligations.h"
#include "verify/semistability.h"

namespace mcv::exec {
namespace {

using verify::ObligationStatus;
using verify::TimeModel;
using verify::check_plant_semistability;
using verify::SemistabilityOptions;

constexpr int kWrist = 6;  // Actuator7

std::shared_ptr<const ControlSystem> balance_system(const TaskSpec& task, CartMassModel model) {
  BalanceDesignOptions o;
  o.cart_mass_model = model;
  BalanceDesign d = make_balance_design(task, o);
  return std::make_shared<const ControlSystem>(std::move(d.system));
}

// The balance equilibrium: the arm at home, the pole upright (PolePin = 0), at rest.
Eigen::VectorXd balance_equilibrium(const models::PlantSpec& spec) {
  models::Plant plant(spec);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(plant.nq());
  q.head(plant.n_arm()) = models::home_configuration(spec.arm);
  return plant_loop_state(q);
}

// The wrist PD of tests/exec/sampled_data_trap_test.cc written as a stateless JointStiffnessController
// (tau = b + D_model qdot + K (q_d - q) - D qdot): the same law with the default sampled-data-safe gains on joints
// 1-6 and Kp = 20 N m/rad, Kd = 5 N m s/rad on the wrist (Kd T / I ~ 18 > 2 at 1 kHz).
std::shared_ptr<const ControlSystem> wrist_pd_system(const Eigen::VectorXd& q_home) {
  const controllers::ArmModel model = controllers::setup_arm_model("kinova_gen3");
  controllers::JointStiffnessController defaults(model);
  controllers::JointStiffnessGains g{defaults.stiffness(), defaults.damping()};
  g.joint_stiffness[kWrist] = 20.0;
  g.joint_damping[kWrist] = 5.0;
  return std::make_shared<const ControlSystem>(
      nullptr, TaskConverter{}, std::make_unique<controllers::JointStiffnessController>(model, g),
      [q_home](const models::Measurements&, const PortValues&) {
        PortValues p;
        p["q_desired"] = q_home;
        return p;
      });
}

double radius(const Json& evidence) { return evidence.at("sampled_data").at("spectral_radius").get<double>(); }
double abscissa(const Json& evidence) { return evidence.at("continuous").at("spectral_abscissa").get<double>(); }

Eigen::MatrixXd phi_of(const verify::Obligation& ob) { return matrix_from_json(ob.evidence.at("Phi"), "Phi"); }

struct DominantMode {
  std::complex<double> lambda;
  Eigen::VectorXcd left;  // w with w^T Phi = lambda w^T, so c_k = w^T dx_k evolves as c_{k+1} = lambda c_k
  double modal(const Eigen::VectorXd& dx) const {
    return std::abs((left.transpose() * dx.cast<std::complex<double>>()).value());
  }
};
// The largest-modulus eigenvalue of Phi, skipping neutral eigenvalues |lambda - 1| <= skip_tol (0: none skipped).
DominantMode dominant_mode(const Eigen::MatrixXd& Phi, double skip_tol = 0.0) {
  Eigen::EigenSolver<Eigen::MatrixXd> es(Phi.transpose());  // eigenvectors of Phi' are left eigenvectors of Phi
  Eigen::Index k = -1;
  for (Eigen::Index i = 0; i < es.eigenvalues().size(); ++i) {
    const std::complex<double> l = es.eigenvalues()[i];
    if (skip_tol > 0.0 && std::abs(l - 1.0) <= skip_tol) continue;
    if (k < 0 || std::abs(l) > std::abs(es.eigenvalues()[k])) k = i;
  }
  return {es.eigenvalues()[k], es.eigenvectors().col(k)};
}

// Executor run from x_eq + dx (plant at rest apart from dx); returns the recorded states minus x_eq, one column
// per tick (the state at the tick, before the control of that tick).
Eigen::MatrixXd executor_deviations(const ControlSystem& system, const models::PlantSpec& spec,
                                    const Eigen::VectorXd& x_eq, const Eigen::VectorXd& dx, int ticks,
                                    RunResult* out = nullptr) {
  models::Plant plant(spec);
  const int nq = plant.nq();
  plant.set_time(0.0);
  plant.set_q((x_eq + dx).head(nq));
  plant.set_qdot((x_eq + dx).tail(nq));
  RunOptions o;
  o.control_period = 1e-3;
  o.duration = ticks * o.control_period;
  RunResult r = run(system, plant, o);
  Eigen::MatrixXd X(2 * nq, static_cast<Eigen::Index>(r.trajectory.samples.size()));
  for (std::size_t k = 0; k < r.trajectory.samples.size(); ++k) {
    const auto& s = r.trajectory.samples[k];
    X.col(static_cast<Eigen::Index>(k)) << s.q - x_eq.head(nq), s.qdot - x_eq.tail(nq);
  }
  if (out) *out = std::move(r);
  return X;
}

class PlantClosedLoopTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { task_ = std::make_unique<TaskSpec>(load_task_spec("tasks/balance.yaml")); }
  static void TearDownTestSuite() { task_.reset(); }
  static std::unique_ptr<TaskSpec> task_;
};
std::unique_ptr<TaskSpec> PlantClosedLoopTest::task_;

TEST_F(PlantClosedLoopTest, BalanceHandDesignCertifiedAndAgreesWithExecutor) {
  const models::PlantSpec spec = task_->plant_spec();
  const auto system = balance_system(*task_, CartMassModel::kWithArmInertia);
  const Eigen::VectorXd x_eq = balance_equilibrium(spec);
  ASSERT_EQ(x_eq.size(), 16);  // 7 arm joints + PolePin, positions and rates

  PlantLoopOptions sd;
  sd.control_period = task_->control_period();
  PlantLoopOptions dt = sd;
  dt.time_model = TimeModel::kDiscrete;
  const auto sampled = make_plant_closed_loop(system, spec, sd);
  const auto discrete = make_plant_closed_loop(system, spec, dt);
  EXPECT_EQ(sampled->time_model(), TimeModel::kSampledData);
  EXPECT_EQ(sampled->input_dimension(), 7);
  EXPECT_EQ(discrete->time_model(), TimeModel::kDiscrete);
  EXPECT_DOUBLE_EQ(discrete->period(), 1e-3);

  // Both forms: the exact ZOH formula from the continuous linearization, and central differences of the map the
  // executor computes (Plant::advance). Equilibrium: the residual of f (sampled-data) / of Phi(x) - x (discrete)
  // is at the level of the controller's model-exact gravity compensation.
  //
  // The 7-joint arm holds 6 end-effector axes and only damps its null-space motion, so the equilibrium is not
  // isolated: every self-motion configuration at rest is one. The strict check (asymptotic stability of the
  // point) is therefore refuted by one neutral eigenvalue 1 of Phi, and the property certified is semistability
  // (exec/plant_closed_loop.h): the neutral mode is tangent to the manifold of equilibria and the transversal
  // spectrum is stable.
  SemistabilityOptions so;
  so.stability.equilibrium_tol = 1e-6;
  const verify::Obligation ob_sd = check_plant_semistability(*sampled, x_eq, so);
  const verify::Obligation ob_dt = check_plant_semistability(*discrete, x_eq, so);
  ASSERT_EQ(ob_sd.status, ObligationStatus::kCertified) << ob_sd.message;
  ASSERT_EQ(ob_dt.status, ObligationStatus::kCertified) << ob_dt.message;
  EXPECT_EQ(ob_sd.evidence.at("strict").at("status"), "refuted");
  ASSERT_EQ(ob_sd.evidence.at("neutral_modes").size(), 1u);
  ASSERT_EQ(ob_dt.evidence.at("neutral_modes").size(), 1u);
  const double rho_sd = ob_sd.evidence.at("transversal_spectral_radius").get<double>();
  const double rho_dt = ob_dt.evidence.at("transversal_spectral_radius").get<double>();
  const double alpha = ob_sd.evidence.at("transversal_spectral_abscissa").get<double>();
  std::printf("balance: %s\n  strict check: %s\n  transversal rho = %.9f (ZOH formula), %.9f (one-period map), "
              "continuous transversal abscissa = %.6g, residuals %.3g / %.3g\n",
              ob_sd.message.c_str(), ob_sd.evidence.at("strict").at("message").get<std::string>().c_str(), rho_sd,
              rho_dt, alpha, ob_sd.evidence.at("equilibrium_residual").get<double>(),
              ob_dt.evidence.at("equilibrium_residual").get<double>());
  EXPECT_LT(rho_sd, 1.0);
  EXPECT_LT(alpha, 0.0);
  // Margin: the slowest transversal mode decays at least as fast as e^{-0.05 t} (time constant below 20 s).
  EXPECT_LT(rho_sd, std::exp(-0.05 * 1e-3));
  // The neutral mode is the arm's self-motion: at rest, the pole upright, the end effector not moving (J v_q = 0).
  {
    const Eigen::VectorXd v = vector_from_json(ob_sd.evidence.at("neutral_modes")[0].at("direction"), "direction");
    EXPECT_LT(v.tail(8).cwiseAbs().maxCoeff(), 1e-6);  // no velocity
    EXPECT_LT(std::abs(v[7]), 1e-6);                   // no pole angle
    models::Plant plant(spec);
    plant.set_q(x_eq.head(8));
    EXPECT_LT((plant.ee_jacobian() * v.head(8)).norm(), 1e-6);
  }
  // The two linearizations of the same map agree: the central-difference one carries the adaptive integrator's
  // error / h (accuracy 1e-8 over h ~ 6e-6 relative: ~1e-3 of the entries' scale), the ZOH one is exact up to
  // the central differences of f and k.
  const Eigen::MatrixXd Phi = phi_of(ob_sd), Phi_dt = phi_of(ob_dt);
  std::printf("balance: ||Phi_zoh - Phi_map|| / ||Phi_zoh|| = %.3g\n", (Phi - Phi_dt).norm() / Phi.norm());
  EXPECT_LT((Phi - Phi_dt).norm() / Phi.norm(), 1e-3);
  EXPECT_NEAR(rho_dt, rho_sd, 1e-4);

  // The executor from a 1e-3 rad pole perturbation against Phi^k dx0 over 0.5 s (500 ticks). Tolerance 5% of the
  // response's peak: the perturbation is small enough that second-order terms are ~1e-3 relative.
  constexpr int kTicks = 500;
  Eigen::VectorXd dx0 = Eigen::VectorXd::Zero(16);
  dx0[7] = 1e-3;
  const Eigen::MatrixXd X = executor_deviations(*system, spec, x_eq, dx0, kTicks);
  ASSERT_EQ(X.cols(), kTicks);
  // The discrete loop iterated is the executor's run: the same ticks, the integrator continued across them; only
  // the tick times are rounded differently (t + T against t0 + (k + 1) T), which moves states by ~1e-16.
  {
    Eigen::VectorXd x = x_eq + dx0, xn(16);
    double max_diff = 0.0;
    for (int k = 0; k < kTicks; ++k) {
      max_diff = std::max(max_diff, (x - x_eq - X.col(k)).cwiseAbs().maxCoeff());
      discrete->step(k * 1e-3, x.data(), xn.data());
      x = xn;
    }
    std::printf("balance: max |iterated one-period map - executor| over %d ticks = %.3g\n", kTicks, max_diff);
    EXPECT_LT(max_diff, 1e-12);
  }
  Eigen::VectorXd lin = dx0;
  double peak = 0.0, err = 0.0;
  Eigen::MatrixXd L(16, kTicks);
  for (int k = 0; k < kTicks; ++k) {
    L.col(k) = lin;
    peak = std::max(peak, lin.norm());
    err = std::max(err, (X.col(k) - lin).norm());
    lin = Phi * lin;
  }
  std::printf("balance: max ||x_k - Phi^k dx0|| / max ||Phi^k dx0|| = %.3g over %d ticks\n", err / peak, kTicks);
  EXPECT_LT(err / peak, 0.05);

  // Observed decay of the dominant transversal mode: the modal coordinate c_k = w^T dx_k of the largest-modulus
  // non-neutral eigenvalue decays as |lambda|^k; compare the executor's rate over ticks 100..499 with the prediction.
  const DominantMode dm = dominant_mode(Phi, so.neutral_tol);
  const double c0 = dm.modal(X.col(100));
  const double c1 = dm.modal(X.col(kTicks - 1));
  const double observed = std::log(c1 / c0) / (kTicks - 1 - 100);
  const double predicted = std::log(std::abs(dm.lambda));
  std::printf("balance: dominant eigenvalue %.9f%+.9fi: log|lambda| per tick = %.6g predicted, %.6g observed\n",
              dm.lambda.real(), dm.lambda.imag(), predicted, observed);
  EXPECT_NEAR(observed, predicted, 0.05 * std::abs(predicted));
}

TEST_F(PlantClosedLoopTest, Gen3WristPdRefutedAtOneKilohertzAndExecutorDiverges) {
  const models::PlantSpec spec;  // the Gen3 alone
  const Eigen::VectorXd home = models::home_configuration(models::ArmType::kKinovaGen3);
  const auto system = wrist_pd_system(home);
  const Eigen::VectorXd x_eq = plant_loop_state(home);
  PlantLoopOptions sd;
  PlantLoopOptions dt;
  dt.time_model = TimeModel::kDiscrete;
  const verify::Obligation ob_sd = verify::check_plant_stability(*make_plant_closed_loop(system, spec, sd), x_eq);
  const verify::Obligation ob_dt = verify::check_plant_stability(*make_plant_closed_loop(system, spec, dt), x_eq);
  ASSERT_EQ(ob_sd.status, ObligationStatus::kRefuted) << ob_sd.message;
  ASSERT_EQ(ob_dt.status, ObligationStatus::kRefuted) << ob_dt.message;
  const double rho_sd = radius(ob_sd.evidence), rho_dt = radius(ob_dt.evidence);
  const double alpha = abscissa(ob_sd.evidence);
  std::printf("wrist: sampled-data rho = %.6f (ZOH formula), %.6f (one-period map); continuous abscissa = %.6g\n",
              rho_sd, rho_dt, alpha);
  EXPECT_LT(alpha, 0.0);     // the continuous loop is stable ...
  EXPECT_GT(rho_sd, 2.0);    // ... the sampled one is not (|lambda| ~ Kd T / I - 1 per tick)
  EXPECT_NEAR(rho_dt, rho_sd, 1e-3 * rho_sd);
  ASSERT_TRUE(ob_sd.counterexample.has_value());
  EXPECT_NE(ob_sd.message.find("sampled-data"), std::string::npos) << ob_sd.message;
  // A genuine instability is not explained away as semistability.
  EXPECT_EQ(check_plant_semistability(*make_plant_closed_loop(system, spec, sd), x_eq).status,
            ObligationStatus::kRefuted);
  EXPECT_EQ(ob_sd.message.find("continuous closed loop"), std::string::npos) << ob_sd.message;

  // The executor: a 1e-9 rad wrist offset grows by the predicted factor per tick while the torque is far from
  // its 9 N m limit. After two ticks the dominant mode leads the others by (rho / |lambda_2|)^2; compare the
  // growth of the modal coordinate over ticks 1..4 with rho (tolerance 2%: the integrator and the neglected
  // second-order terms are far below it at this amplitude).
  Eigen::VectorXd dx0 = Eigen::VectorXd::Zero(14);
  dx0[kWrist] = 1e-9;
  RunResult r;
  const Eigen::MatrixXd X = executor_deviations(*system, spec, x_eq, dx0, 6, &r);
  ASSERT_EQ(X.cols(), 6);
  const DominantMode dm = dominant_mode(phi_of(ob_sd));
  const auto c = [&](int k) { return dm.modal(X.col(k)); };
  const double growth = std::pow(c(4) / c(1), 1.0 / 3.0);
  std::printf("wrist: executor growth per tick %.6f, predicted |lambda| = %.6f; |dq_wrist| after 5 ticks = %.3g\n",
              growth, std::abs(dm.lambda), std::abs(X(kWrist, 5)));
  EXPECT_NEAR(growth, std::abs(dm.lambda), 0.02 * std::abs(dm.lambda));
  EXPECT_GT(std::abs(X(kWrist, 5)), 1e3 * dx0[kWrist]);  // grew by three orders of magnitude in 5 ticks
  for (const auto& s : r.trajectory.samples) EXPECT_FALSE(s.saturated[kWrist]);  // still linear: no saturation
}

TEST_F(PlantClosedLoopTest, CartOnlyBalanceModelRefuted) {
  const models::PlantSpec spec = task_->plant_spec();
  const auto system = balance_system(*task_, CartMassModel::kCartOnly);
  const Eigen::VectorXd x_eq = balance_equilibrium(spec);
  PlantLoopOptions sd;
  PlantLoopOptions dt;
  dt.time_model = TimeModel::kDiscrete;
  const verify::Obligation ob_sd = verify::check_plant_stability(*make_plant_closed_loop(system, spec, sd), x_eq);
  const verify::Obligation ob_dt = verify::check_plant_stability(*make_plant_closed_loop(system, spec, dt), x_eq);
  ASSERT_EQ(ob_sd.status, ObligationStatus::kRefuted) << ob_sd.message;
  ASSERT_EQ(ob_dt.status, ObligationStatus::kRefuted) << ob_dt.message;
  const double rho_sd = radius(ob_sd.evidence), rho_dt = radius(ob_dt.evidence);
  std::printf("cart-only: sampled-data rho = %.9f (ZOH formula), %.9f (one-period map); continuous abscissa = "
              "%.6g\n",
              rho_sd, rho_dt, abscissa(ob_sd.evidence));
  EXPECT_GT(rho_sd, 1.0);
  EXPECT_NEAR(rho_dt, rho_sd, 1e-4);
  // The counterexample is a perturbation of the equilibrium along the unstable mode.
  ASSERT_TRUE(ob_sd.counterexample.has_value());
  EXPECT_EQ(ob_sd.counterexample->initial_state.size(), 16);
  EXPECT_GT(ob_sd.counterexample->value, 1.0);
  EXPECT_EQ(check_plant_semistability(*make_plant_closed_loop(system, spec, sd), x_eq).status,
            ObligationStatus::kRefuted);
}

TEST_F(PlantClosedLoopTest, RejectsBadArguments) {
  const models::PlantSpec spec;
  const Eigen::VectorXd home = models::home_configuration(models::ArmType::kKinovaGen3);
  EXPECT_THROW(make_plant_closed_loop(nullptr, spec), InputError);
  const auto system = wrist_pd_system(home);
  PlantLoopOptions o;
  o.time_model = TimeModel::kContinuous;
  EXPECT_THROW(make_plant_closed_loop(system, spec, o), InputError);
  o = PlantLoopOptions{};
  o.control_period = 0.0;
  EXPECT_THROW(make_plant_closed_loop(system, spec, o), InputError);
  // A stateful system (a PIDController as the task controller) is rejected, naming the controller.
  const controllers::ArmModel model = controllers::setup_arm_model("kinova_gen3");
  controllers::PidGains g;
  g.kp = g.kd = Eigen::VectorXd::Ones(1);
  g.ki = Eigen::VectorXd::Zero(1);
  g.u_min = Eigen::VectorXd::Constant(1, -INFINITY);
  g.u_max = Eigen::VectorXd::Constant(1, INFINITY);
  const auto pid = std::make_shared<const ControlSystem>(
      std::make_unique<controllers::PidController>(g),
      [](const models::Measurements& y) {
        PortValues p;
        p["error"] = Eigen::VectorXd::Constant(1, -y.arm_position[kWrist]);
        return p;
      },
      std::make_unique<controllers::JointStiffnessController>(model),
      [home](const models::Measurements&, const PortValues&) {
        PortValues p;
        p["q_desired"] = home;
        return p;
      });
  try {
    make_plant_closed_loop(pid, spec);
    ADD_FAILURE() << "a stateful system was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("PIDController"), std::string::npos) << e.what();
  }
  // The discrete loop has no rhs; the sampled-data loop no step.
  const auto sampled = make_plant_closed_loop(system, spec);
  o = PlantLoopOptions{};
  o.time_model = TimeModel::kDiscrete;
  const auto discrete = make_plant_closed_loop(system, spec, o);
  Eigen::VectorXd x = plant_loop_state(home), y(14), u(7);
  EXPECT_THROW(sampled->step(0.0, x.data(), y.data()), std::logic_error);
  EXPECT_THROW(discrete->rhs(0.0, x.data(), u.data(), y.data()), std::logic_error);
  // A clone evaluates the same map.
  Eigen::VectorXd y2(14);
  x[kWrist] += 1e-3;
  discrete->step(0.0, x.data(), y.data());
  discrete->clone()->step(0.0, x.data(), y2.data());
  EXPECT_EQ(y, y2);
}

}  // namespace
}  // namespace mcv::exec
