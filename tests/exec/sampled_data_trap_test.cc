// The sampled-data trap of robots-and-scenes.md: a PD on the Gen3 wrist (joint 7, inertia ~2.7e-4 kg m^2) with
// Kd = 5 N m s/rad is stable in continuous time but unstable at 1 kHz with zero-order hold (Kd T / I ~ 18 > 2).
// The executor must show the divergence; the same gains at a 1e-5 s period (Kd T / I ~ 0.2) stay stable.

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "controllers/arm_controllers.h"
#include "controllers/linear_controllers.h"
#include "exec/executor.h"
#include "verify/lqr.h"

namespace mcv::exec {
namespace {

constexpr int kWrist = 6;         // Actuator7
constexpr double kKp = 20.0;      // N m/rad
constexpr double kKd = 5.0;       // N m s/rad
constexpr double kOffset = 0.05;  // rad, initial wrist error

// Wrist PD as the task controller (PIDController with ki = 0); the other joints held by a JointStiffnessController
// with its default (sampled-data safe) gains and zero gains on the wrist, which receives the PD torque as
// feedforward.
ControlSystem wrist_pd_system(const Eigen::VectorXd& q_home) {
  const controllers::ArmModel model = controllers::setup_arm_model("kinova_gen3");
  controllers::PidGains g;
  g.kp = Eigen::VectorXd::Constant(1, kKp);
  g.ki = Eigen::VectorXd::Zero(1);
  g.kd = Eigen::VectorXd::Constant(1, kKd);
  g.u_min = Eigen::VectorXd::Constant(1, -INFINITY);
  g.u_max = Eigen::VectorXd::Constant(1, INFINITY);
  auto tracking = std::make_unique<controllers::JointStiffnessController>(model);
  controllers::JointStiffnessGains jg{tracking->stiffness(), tracking->damping()};
  jg.joint_stiffness[kWrist] = 0.0;
  jg.joint_damping[kWrist] = 0.0;
  const double target = q_home[kWrist];
  return ControlSystem(
      std::make_unique<controllers::PidController>(g),
      [target](const models::Measurements& y) {
        PortValues p;
        p["error"] = Eigen::VectorXd::Constant(1, target - y.arm_position[kWrist]);
        p["error_rate"] = Eigen::VectorXd::Constant(1, -y.arm_velocity[kWrist]);
        return p;
      },
      std::make_unique<controllers::JointStiffnessController>(model, jg),
      [q_home](const models::Measurements&, const PortValues& task) {
        PortValues p;
        p["q_desired"] = q_home;
        Eigen::VectorXd ff = Eigen::VectorXd::Zero(q_home.size());
        ff[kWrist] = task.at("task_u")[0];
        p["tau_feedforward"] = ff;
        return p;
      });
}

struct Start {
  std::unique_ptr<models::Plant> plant;
  Eigen::VectorXd home;
};

Start wrist_offset_start() {
  Start s{std::make_unique<models::Plant>(models::PlantSpec{}), models::home_configuration(models::ArmType::kKinovaGen3)};
  Eigen::VectorXd q = s.home;
  q[kWrist] += kOffset;
  s.plant->set_q(q);
  s.plant->set_qdot(Eigen::VectorXd::Zero(s.plant->nq()));
  return s;
}

// Spectral radius of the one-period map of the single-joint loop I q'' = -Kp q - Kd q' under ZOH at T.
double zoh_spectral_radius(double inertia, double T) {
  Eigen::Matrix2d A;
  A << 0, 1, 0, 0;
  const Eigen::Vector2d B(0, 1.0 / inertia);
  const verify::ZohDiscretization d = verify::discretize_zoh(A, B, T);
  const Eigen::RowVector2d K(kKp, kKd);
  return (d.Ad - d.Bd * K).eigenvalues().cwiseAbs().maxCoeff();
}

TEST(SampledDataTrap, AnalyticPrediction) {
  models::Plant plant{models::PlantSpec{}};
  const Eigen::MatrixXd M = plant.mass_matrix();
  const double I_diag = M(kWrist, kWrist);
  const double I_eff = 1.0 / M.inverse()(kWrist, kWrist);  // the wrist's inertia with the other joints free
  EXPECT_NEAR(I_diag, 2.7e-4, 0.5e-4);  // robots-and-scenes.md
  EXPECT_GT(kKd * 1e-3 / I_diag, 2.0);  // the trap: Kd T / I > 2 at 1 kHz
  // Continuous time: I s^2 + Kd s + Kp has both roots in the open left half plane for any I, Kp, Kd > 0.
  for (double I : {I_diag, I_eff}) {
    const double disc = kKd * kKd - 4 * I * kKp;
    const double slow = disc >= 0 ? (-kKd + std::sqrt(disc)) / (2 * I) : -kKd / (2 * I);
    EXPECT_LT(slow, 0.0);
    EXPECT_GT(zoh_spectral_radius(I, 1e-3), 1.0) << "I = " << I;   // unstable at 1 kHz
    EXPECT_LT(zoh_spectral_radius(I, 1e-5), 1.0) << "I = " << I;   // stable at 100 kHz
  }
}

// At 1 kHz the linear loop's unstable mode (|lambda| ~ 17 per tick) grows until the wrist torque saturates at its
// 9 N m limit; from then on the wrist chatters bang-bang at tens of rad/s and walks away from its target.
TEST(SampledDataTrap, ExecutorShowsTheInstabilityAt1kHz) {
  constexpr double kWristVelocityLimit = 1.2218;  // rad/s, robots-and-scenes.md
  {
    Start s = wrist_offset_start();
    RunOptions o;
    o.control_period = 1e-3;
    o.duration = 0.2;
    const RunResult r = run(wrist_pd_system(s.home), *s.plant, o);
    ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;  // saturation bounds |qdot| below the default 50
    double max_rate = 0.0;
    std::size_t saturated = 0;
    for (const auto& x : r.trajectory.samples) {
      max_rate = std::max(max_rate, std::abs(x.qdot[kWrist]));
      saturated += x.saturated[kWrist] ? 1 : 0;
    }
    EXPECT_GT(max_rate, 10 * kWristVelocityLimit);
    EXPECT_GT(saturated, r.trajectory.samples.size() * 9 / 10);  // bang-bang on (nearly) every tick
    EXPECT_GT(std::abs(s.plant->q()[kWrist] - s.home[kWrist]), 4 * kOffset);  // walked away, not converged
  }
  {
    // With a divergence bound of 8x the wrist's velocity limit, the executor stops and reports it.
    Start s = wrist_offset_start();
    RunOptions o;
    o.control_period = 1e-3;
    o.duration = 1.0;
    o.divergence_velocity = 8 * kWristVelocityLimit;
    const RunResult r = run(wrist_pd_system(s.home), *s.plant, o);
    EXPECT_EQ(r.status, RunStatus::kDiverged) << "ended at " << r.end_time;
    EXPECT_LT(r.end_time, 0.01);  // within a few ticks
  }
}

TEST(SampledDataTrap, SameGainsStableWithFinePeriod) {
  Start s = wrist_offset_start();
  const ControlSystem system = wrist_pd_system(s.home);
  RunOptions o;
  o.control_period = 1e-5;  // Kd T / I ~ 0.19
  o.duration = 0.05;        // 5000 ticks: ~900 time constants I / Kd of the fast mode
  const RunResult r = run(system, *s.plant, o);
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  double max_error = 0.0, max_rate = 0.0;
  for (const auto& x : r.trajectory.samples) {
    max_error = std::max(max_error, std::abs(x.q[kWrist] - s.home[kWrist]));
    max_rate = std::max(max_rate, std::abs(x.qdot[kWrist]));
  }
  // The overdamped PD creeps back without overshoot: the error never grows beyond the initial offset (plus the
  // small coupling with the other joints) and the wrist never moves fast.
  EXPECT_LE(max_error, kOffset * 1.02);
  EXPECT_LT(max_rate, 1.0);
  EXPECT_LT(std::abs(s.plant->q()[kWrist] - s.home[kWrist]), kOffset);
}

}  // namespace
}  // namespace mcv::exec
