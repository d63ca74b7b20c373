// The plant's allocation-light paths used by the 1 kHz control loop: evaluate_dynamics (M, bias, gravity, J, pose,
// twist, Jdot qdot from one realization) against the separate queries and finite differences, measurements into a
// reused bundle, set_state, the further integrators and the fixed-step option with their statistics.

#include <gtest/gtest.h>

#include <random>

#include "core/error.h"
#include "models/plant.h"
#include "core/rng.h"

namespace mcv::models {
namespace {

constexpr std::uint64_t kSeed = 11;
constexpr double kTick = 1e-3;  // s
// evaluate_dynamics computes M, J and gravity by its own composite-body and hinge-column sums from Simbody's
// body transforms, mass properties and hinge columns (the separate queries use calcM, calcFrameJacobian and
// gravity_body_forces_into), on the same realized state: the entries are O(1) and results agree to round-off.
constexpr double kSameOperatorTolerance = 1e-12;

PlantSpec scene_spec() {
  PlantSpec spec;
  spec.scene.add(CartPoleSpec());
  spec.scene.boxes.push_back(BoxSpec{"table", Eigen::Vector3d(0.5, 0.0, 0.3), Eigen::Vector3d(0.4, 0.4, 0.05)});
  return spec;
}

Eigen::VectorXd random_vector(int n, Rng& rng, double scale) {
  std::uniform_real_distribution<double> d(-scale, scale);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = d(rng);
  return v;
}

void set_random_state(Plant& plant, Rng& rng) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(plant.nq());
  q.head(plant.n_arm()) = home_configuration(plant.spec().arm) + random_vector(plant.n_arm(), rng, 0.5);
  const int n_objects = plant.nq() - plant.n_arm();
  if (n_objects > 0) q.tail(n_objects) = random_vector(n_objects, rng, 1.0);
  plant.set_q(q);
  plant.set_qdot(random_vector(plant.nq(), rng, 1.0));
}

TEST(EvaluateDynamics, MatchesTheSeparateQueries) {
  Plant plant(scene_spec());
  Rng rng(kSeed);
  DynamicsTerms t;
  for (int trial = 0; trial < 5; ++trial) {
    set_random_state(plant, rng);
    plant.evaluate_dynamics(t);
    EXPECT_LT((t.M - plant.mass_matrix()).cwiseAbs().maxCoeff(), kSameOperatorTolerance);
    EXPECT_LT((t.bias - plant.bias_forces()).cwiseAbs().maxCoeff(), kSameOperatorTolerance);
    EXPECT_LT((t.gravity - plant.gravity_forces()).cwiseAbs().maxCoeff(), kSameOperatorTolerance);
    EXPECT_LT((t.J - plant.ee_jacobian()).cwiseAbs().maxCoeff(), kSameOperatorTolerance);
    EXPECT_LT((t.pose - plant.ee_pose()).cwiseAbs().maxCoeff(), kSameOperatorTolerance);
    EXPECT_LT((t.twist - plant.ee_twist()).cwiseAbs().maxCoeff(), kSameOperatorTolerance);
    // Of another body, and of a frame on the ground (zero Jacobian and twist).
    plant.evaluate_dynamics(t, "Pole");
    EXPECT_LT((t.J - plant.body_jacobian("Pole")).cwiseAbs().maxCoeff(), kSameOperatorTolerance);
    EXPECT_LT((t.pose - plant.body_pose("Pole")).cwiseAbs().maxCoeff(), kSameOperatorTolerance);
    EXPECT_LT((t.twist - plant.body_velocity("Pole")).cwiseAbs().maxCoeff(), kSameOperatorTolerance);
    plant.evaluate_dynamics(t, "table");
    EXPECT_EQ(t.J.cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ(t.twist.cwiseAbs().maxCoeff(), 0.0);
    EXPECT_LT((t.pose - plant.body_pose("table")).cwiseAbs().maxCoeff(), kSameOperatorTolerance);
  }
  EXPECT_THROW(plant.evaluate_dynamics(t, "no_such_body"), InputError);
}

// The same on the Panda (another tree: its flange frame on link 7, the hand links fixed to it).
TEST(EvaluateDynamics, MatchesTheSeparateQueriesOnThePanda) {
  PlantSpec spec;
  spec.arm = ArmType::kFrankaPanda;
  Plant plant(spec);
  Rng rng(kSeed + 6);
  DynamicsTerms t;
  for (int trial = 0; trial < 5; ++trial) {
    set_random_state(plant, rng);
    plant.evaluate_dynamics(t);
    EXPECT_LT((t.M - plant.mass_matrix()).cwiseAbs().maxCoeff(), kSameOperatorTolerance);
    EXPECT_LT((t.bias - plant.bias_forces()).cwiseAbs().maxCoeff(), kSameOperatorTolerance);
    EXPECT_LT((t.gravity - plant.gravity_forces()).cwiseAbs().maxCoeff(), kSameOperatorTolerance);
    EXPECT_LT((t.J - plant.ee_jacobian()).cwiseAbs().maxCoeff(), kSameOperatorTolerance);
  }
}

// Jdot qdot = d/dt (J(q(t))) qdot along q(t) = q + t qdot, by central differences with step h: truncation error
// ~h^2 |J'''| ~ 1e-8 and round-off ~eps |J| / h ~ 1e-10 at h = 1e-4 for O(1) rates.
TEST(EvaluateDynamics, JdotQdotMatchesFiniteDifferences) {
  Plant plant(scene_spec());
  Rng rng(kSeed + 1);
  constexpr double h = 1e-4;
  constexpr double kFiniteDifferenceTolerance = 1e-6;
  DynamicsTerms t;
  for (int trial = 0; trial < 5; ++trial) {
    set_random_state(plant, rng);
    const Eigen::VectorXd q = plant.q(), qdot = plant.qdot();
    plant.evaluate_dynamics(t);
    const Vector6d jdot_qdot = t.jdot_qdot;
    plant.set_q(q + h * qdot);
    const Eigen::MatrixXd Jp = plant.ee_jacobian();
    plant.set_q(q - h * qdot);
    const Eigen::MatrixXd Jm = plant.ee_jacobian();
    const Vector6d reference = (Jp - Jm) / (2 * h) * qdot;
    EXPECT_LT((jdot_qdot - reference).cwiseAbs().maxCoeff(), kFiniteDifferenceTolerance)
        << "trial " << trial << ": " << jdot_qdot.transpose() << " vs " << reference.transpose();
  }
}

void expect_same(const Measurements& a, const Measurements& b) {
  EXPECT_EQ(a.time, b.time);
  EXPECT_EQ(a.arm_position, b.arm_position);
  EXPECT_EQ(a.arm_velocity, b.arm_velocity);
  EXPECT_EQ(a.ee_pose, b.ee_pose);
  EXPECT_EQ(a.ee_twist, b.ee_twist);
  EXPECT_EQ(a.ee_wrench, b.ee_wrench);
  ASSERT_EQ(a.joint_states.size(), b.joint_states.size());
  for (const auto& [name, js] : a.joint_states) {
    ASSERT_EQ(b.joint_states.count(name), 1u) << name;
    EXPECT_EQ(js.positions, b.joint_states.at(name).positions);
    EXPECT_EQ(js.velocities, b.joint_states.at(name).velocities);
  }
  EXPECT_EQ(a.body_poses, b.body_poses);
  EXPECT_EQ(a.body_velocities, b.body_velocities);
}

TEST(Measurements, IntoAReusedBundleEqualsAFreshOne) {
  Plant plant(scene_spec());
  Rng rng(kSeed + 2);
  Measurements reused;
  for (int trial = 0; trial < 3; ++trial) {
    set_random_state(plant, rng);
    plant.advance(plant.gravity_forces().head(plant.n_arm()), plant.time() + kTick);
    plant.measurements(reused);
    expect_same(reused, plant.measurements());
  }
  // A bundle filled by another plant (other joint and body names, same counts or not) is rebuilt.
  PlantSpec panda;
  panda.arm = ArmType::kFrankaPanda;
  Plant other(panda);
  other.measurements(reused);
  expect_same(reused, other.measurements());
  plant.measurements(reused);
  expect_same(reused, plant.measurements());
}

TEST(SetState, EqualsSetQThenSetQdotAndChecksSizes) {
  Plant a(scene_spec()), b(scene_spec());
  Rng rng(kSeed + 3);
  set_random_state(a, rng);
  b.set_state(a.q(), a.qdot());
  EXPECT_EQ(a.q(), b.q());
  EXPECT_EQ(a.qdot(), b.qdot());
  EXPECT_EQ(a.mass_matrix(), b.mass_matrix());
  EXPECT_THROW(b.set_state(Eigen::VectorXd::Zero(3), a.qdot()), InputError);
  EXPECT_THROW(b.set_state(a.q(), Eigen::VectorXd::Zero(3)), InputError);
  Eigen::VectorXd bad = a.q();
  bad[0] = NAN;
  EXPECT_THROW(b.set_state(bad, a.qdot()), InputError);
}

// The fixed-step options and RungeKuttaFeldberg against RungeKuttaMerson at 1e-8 over 0.2 s of the cart-pole scene under gravity
// compensation plus random torques (as Advance.IntegratorsAgree): agreement within tolerances set by each
// method's order at h = 1 ms (the SemiExplicitEuler2 and Verlet options are low order and measured only in the
// benchmark's accuracy table, benchmarks/RESULTS.md "Executor").
TEST(Integrators, AllOptionsAgreeWithMerson) {
  struct Case {
    const char* name;
    PlantOptions::Integrator integrator;
    double fixed_step;
    double q_tolerance;
  };
  constexpr int kTicks = 200;
  const Case cases[] = {
      {"RungeKutta3 fixed 1 ms", PlantOptions::Integrator::kRungeKutta3, kTick, 1e-5},
      {"RungeKuttaMerson fixed 1 ms", PlantOptions::Integrator::kRungeKuttaMerson, kTick, 1e-6},
      {"RungeKuttaFeldberg", PlantOptions::Integrator::kRungeKuttaFeldberg, 0.0, 1e-6},
      // Our explicit rules (Simbody's RungeKutta3 is Kutta's rule as well: same bound); Heun, 2nd order, is
      // measured at 1.6e-5 rad over the 10 s balance run (benchmarks/RESULTS.md "Executor"), 2e-4 rad here.
      {"ExplicitKutta3 fixed 1 ms", PlantOptions::Integrator::kExplicitKutta3, kTick, 1e-5},
      {"ExplicitHeun fixed 1 ms", PlantOptions::Integrator::kExplicitHeun, kTick, 2e-4},
  };
  for (const Case& c : cases) {
    PlantSpec spec = scene_spec();
    Plant reference(spec);
    spec.options.integrator = c.integrator;
    spec.options.fixed_step = c.fixed_step;
    Plant plant(spec);
    Rng rng(kSeed + 4);
    const Eigen::VectorXd qdot0 = random_vector(plant.nq(), rng, 0.3);
    reference.set_qdot(qdot0);
    plant.set_qdot(qdot0);
    for (int k = 1; k <= kTicks; ++k) {
      const Eigen::VectorXd tau = reference.gravity_forces().head(7) + random_vector(7, rng, 1.0);
      reference.advance(tau, k * kTick);
      plant.advance(tau, k * kTick);
    }
    EXPECT_LT((reference.q() - plant.q()).cwiseAbs().maxCoeff(), c.q_tolerance) << c.name;
    if (c.fixed_step > 0.0) {
      // Exactly one step per tick, none rejected.
      const IntegratorStatistics s = plant.integrator_statistics();
      EXPECT_EQ(s.steps_taken, kTicks) << c.name;
      EXPECT_EQ(s.steps_attempted, kTicks) << c.name;
    }
  }
}

TEST(Integrators, StatisticsSurviveRestarts) {
  PlantSpec spec = scene_spec();
  spec.options.fixed_step = kTick;
  Plant plant(spec);
  EXPECT_EQ(plant.integrator_statistics().steps_taken, 0);
  for (int k = 1; k <= 10; ++k) plant.advance(plant.gravity_forces().head(7), k * kTick);
  const IntegratorStatistics a = plant.integrator_statistics();
  EXPECT_GE(a.steps_taken, 10);
  EXPECT_GE(a.realizations, a.steps_taken);
  plant.set_q(plant.q());  // restarts the integrator
  for (int k = 11; k <= 20; ++k) plant.advance(plant.gravity_forces().head(7), k * kTick);
  const IntegratorStatistics b = plant.integrator_statistics();
  EXPECT_GE(b.steps_taken, a.steps_taken + 10);
  EXPECT_GE(b.realizations, a.realizations + b.steps_taken - a.steps_taken);
}

// Our explicit Kutta3 rule and Simbody's RungeKutta3 at the same fixed step take the same steps: Simbody's
// RungeKutta3 is Kutta's third-order rule, so the trajectories agree to round-off accumulated over 200 steps.
TEST(Integrators, ExplicitKutta3MatchesSimbodyRungeKutta3) {
  constexpr int kTicks = 200;
  constexpr double kRoundOffTolerance = 1e-10;
  PlantSpec spec = scene_spec();
  spec.options.fixed_step = kTick;
  spec.options.integrator = PlantOptions::Integrator::kRungeKutta3;
  Plant simbody(spec);
  spec.options.integrator = PlantOptions::Integrator::kExplicitKutta3;
  Plant ours(spec);
  Rng rng(kSeed + 5);
  const Eigen::VectorXd qdot0 = random_vector(ours.nq(), rng, 0.3);
  simbody.set_qdot(qdot0);
  ours.set_qdot(qdot0);
  for (int k = 1; k <= kTicks; ++k) {
    const Eigen::VectorXd tau = simbody.gravity_forces().head(7) + random_vector(7, rng, 1.0);
    simbody.advance(tau, k * kTick);
    ours.advance(tau, k * kTick);
    ASSERT_EQ(ours.time(), k * kTick);  // ends exactly at the tick
  }
  EXPECT_LT((simbody.q() - ours.q()).cwiseAbs().maxCoeff(), kRoundOffTolerance);
  EXPECT_LT((simbody.qdot() - ours.qdot()).cwiseAbs().maxCoeff(), kRoundOffTolerance);
  const IntegratorStatistics s = ours.integrator_statistics();
  EXPECT_EQ(s.steps_taken, kTicks);
  EXPECT_EQ(s.steps_attempted, kTicks);
  EXPECT_EQ(s.realizations, 3 * kTicks);
}

// A tick longer than the fixed step is split into whole steps plus one shortened step ending at the tick; the
// state can be set between ticks (no integrator history to restart).
TEST(Integrators, ExplicitRulesSplitLongTicksAndAcceptStateChanges) {
  PlantSpec spec = scene_spec();
  spec.options.fixed_step = kTick;
  spec.options.integrator = PlantOptions::Integrator::kExplicitHeun;
  Plant plant(spec);
  plant.advance(plant.gravity_forces().head(7), 2.5 * kTick);
  EXPECT_EQ(plant.time(), 2.5 * kTick);
  EXPECT_EQ(plant.integrator_statistics().steps_taken, 3);
  EXPECT_EQ(plant.integrator_statistics().realizations, 6);
  plant.set_q(plant.q());
  plant.advance(plant.gravity_forces().head(7), 3.5 * kTick);
  EXPECT_EQ(plant.integrator_statistics().steps_taken, 4);
  // Gravity compensation with the arm at rest keeps it at rest up to the pole's reaction (small over 3.5 ms).
  EXPECT_LT(plant.qdot().head(7).cwiseAbs().maxCoeff(), 1e-2);
}

TEST(Integrators, ExplicitRulesNeedAFixedStepAndNoConstraints) {
  PlantSpec spec = scene_spec();
  spec.options.integrator = PlantOptions::Integrator::kExplicitHeun;
  EXPECT_THROW(Plant{spec}, InputError);  // fixed_step = 0
  spec.options.fixed_step = kTick;
  spec.options.weld_end_effector = true;
  EXPECT_THROW(Plant{spec}, InputError);
  spec.options.integrator = PlantOptions::Integrator::kExplicitKutta3;
  EXPECT_THROW(Plant{spec}, InputError);
}

TEST(Integrators, RejectsBadStepOptions) {
  PlantSpec spec = scene_spec();
  spec.options.fixed_step = -1e-3;
  EXPECT_THROW(Plant{spec}, InputError);
  spec.options.fixed_step = 0.0;
  spec.options.max_step = NAN;
  EXPECT_THROW(Plant{spec}, InputError);
}

}  // namespace
}  // namespace mcv::models
