// Dynamics of the Simbody plant: mass matrix, bias and gravity forces against independent Eigen computations,
// forward dynamics consistency, energy conservation, gravity compensation over 5 s at 1 kHz, the integrator's
// continuation between ticks, clones, and the end-effector weld's reaction wrench.

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "models/plant.h"
#include "reference_dynamics.h"

namespace mcv::models {
namespace {

using testing::random_configuration;

constexpr std::uint64_t kSeed = 7;
constexpr double kTick = 1e-3;  // s: the executor's 1 kHz control period
// Reference M and gravity torques use central-difference Jacobians (error ~1e-8 in J, see reference_dynamics.h)
// multiplied by O(1..10) masses: 1e-6 relative to the largest entry.
constexpr double kReferenceTolerance = 1e-6;
// Identities between Simbody operators (M, bias, forward dynamics) hold to round-off of O(100) flops.
constexpr double kIdentityTolerance = 1e-9;

PlantSpec spec_for(ArmType arm) {
  PlantSpec spec;
  spec.arm = arm;
  return spec;
}

Eigen::VectorXd random_velocity(int n, Rng& rng, double scale) {
  std::uniform_real_distribution<double> d(-scale, scale);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = d(rng);
  return v;
}

class BothArms : public ::testing::TestWithParam<ArmType> {};

TEST_P(BothArms, MassMatrixIsSymmetricPositiveDefiniteAndMatchesReference) {
  Plant plant(spec_for(GetParam()));
  const RobotDescription robot = load_urdf(urdf_path(GetParam()));
  Rng rng(kSeed);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = random_configuration(robot, rng);
    plant.set_q(q);
    const Eigen::MatrixXd M = plant.mass_matrix();
    ASSERT_EQ(M.rows(), 7);
    EXPECT_LT((M - M.transpose()).norm(), kIdentityTolerance * M.norm());
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(M);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0) << "eigenvalues " << eig.eigenvalues().transpose();
    const Eigen::MatrixXd M_ref = testing::reference_mass_matrix(robot, q);
    EXPECT_LT((M - M_ref).cwiseAbs().maxCoeff(), kReferenceTolerance * M.cwiseAbs().maxCoeff())
        << "M =\n" << M << "\nreference =\n" << M_ref;
    // Kinetic energy is the quadratic form of M.
    const Eigen::VectorXd qdot = random_velocity(7, rng, 1.0);
    plant.set_qdot(qdot);
    EXPECT_NEAR(plant.kinetic_energy(), 0.5 * qdot.dot(M * qdot), kIdentityTolerance);
  }
}

TEST_P(BothArms, GravityForcesMatchPotentialGradient) {
  Plant plant(spec_for(GetParam()));
  const RobotDescription robot = load_urdf(urdf_path(GetParam()));
  Rng rng(kSeed + 1);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = random_configuration(robot, rng);
    plant.set_q(q);
    const Eigen::VectorXd g = plant.gravity_forces();
    const Eigen::VectorXd g_ref = testing::reference_gravity_torques(robot, q, 9.81);
    EXPECT_LT((g - g_ref).cwiseAbs().maxCoeff(), kReferenceTolerance * std::max(1.0, g.cwiseAbs().maxCoeff()))
        << "g = " << g.transpose() << "\nreference = " << g_ref.transpose();
    // At zero velocity the bias is gravity alone.
    EXPECT_LT((plant.bias_forces() - g).norm(), kIdentityTolerance * std::max(1.0, g.norm()));
  }
}

TEST_P(BothArms, ForwardDynamicsSatisfiesEquationsOfMotion) {
  Plant plant(spec_for(GetParam()));  // with URDF damping
  const RobotDescription robot = load_urdf(urdf_path(GetParam()));
  Rng rng(kSeed + 2);
  Eigen::VectorXd damping(7);
  for (int i = 0; i < 7; ++i) damping[i] = plant.joints()[i].damping;
  for (int trial = 0; trial < 5; ++trial) {
    plant.set_q(random_configuration(robot, rng));
    const Eigen::VectorXd qdot = random_velocity(7, rng, 1.5);
    plant.set_qdot(qdot);
    const Eigen::VectorXd tau = random_velocity(7, rng, 5.0);
    const Eigen::VectorXd qdd = plant.forward_dynamics(tau);
    const Eigen::VectorXd lhs = plant.mass_matrix() * qdd + plant.bias_forces();
    const Eigen::VectorXd rhs = tau - damping.cwiseProduct(qdot);
    EXPECT_LT((lhs - rhs).norm(), kIdentityTolerance * std::max(1.0, rhs.norm()))
        << "lhs " << lhs.transpose() << "\nrhs " << rhs.transpose();
  }
}

// Zero torque, no damping, gravity on: total energy is conserved by the dynamics, so its drift over 2 s measures
// the integrator (accuracy 1e-8 per step) and the ticking; 1e-6 of the energy scale allows ~1e-9 per tick.
TEST(Energy, ConservedWithoutDampingOrTorque) {
  PlantSpec spec;
  spec.scene.add(CartPoleSpec());
  spec.options.joint_damping = false;
  Plant plant(spec);
  Rng rng(kSeed + 3);
  plant.set_qdot(random_velocity(plant.nq(), rng, 0.5));
  const double e0 = plant.kinetic_energy() + plant.potential_energy();
  // Energy scale: the kinetic energy plus the potential energy swing the arm can release (m g over ~1 m).
  double mass = 0.0;
  for (const TreeBody& b : load_urdf(urdf_path(ArmType::kKinovaGen3)).bodies) mass += b.mass;
  const double scale = plant.kinetic_energy() + mass * 9.81 * 1.0;
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(7);
  double worst = 0.0;
  for (int k = 1; k <= 2000; ++k) {
    plant.advance(zero, k * kTick);
    worst = std::max(worst, std::abs(plant.kinetic_energy() + plant.potential_energy() - e0));
  }
  EXPECT_NEAR(plant.time(), 2.0, 1e-12);
  EXPECT_GT((plant.q() - home_configuration(ArmType::kKinovaGen3)).head(7).norm(), 0.1);  // it really moved
  EXPECT_LT(worst / scale, 1e-6) << "worst drift " << worst << " J of scale " << scale << " J";
}

// tau = gravity_forces() recomputed every 1 ms tick (zero-order hold) keeps the arm at its home pose.
TEST_P(BothArms, GravityCompensationHoldsHomeForFiveSeconds) {
  Plant plant(spec_for(GetParam()));
  const Eigen::VectorXd q0 = plant.q();
  double worst = 0.0;
  for (int k = 1; k <= 5000; ++k) {
    plant.advance(plant.gravity_forces().head(7), k * kTick);
    worst = std::max(worst, (plant.q() - q0).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-3) << "largest joint deviation " << worst << " rad";
}

INSTANTIATE_TEST_SUITE_P(Arms, BothArms, ::testing::Values(ArmType::kKinovaGen3, ArmType::kFrankaPanda),
                         [](const auto& info) { return std::string(to_string(info.param)); });

// The integrator carried over between ticks gives the same trajectory as one restarted at every tick.
TEST(Advance, ContinuationEqualsRestart) {
  PlantSpec spec;
  spec.scene.add(CartPoleSpec());
  Plant carried(spec), restarted(spec);
  Rng rng(kSeed + 4);
  const Eigen::VectorXd qdot0 = random_velocity(carried.nq(), rng, 0.3);
  carried.set_qdot(qdot0);
  restarted.set_qdot(qdot0);
  for (int k = 1; k <= 200; ++k) {
    const Eigen::VectorXd tau = carried.gravity_forces().head(7) + random_velocity(7, rng, 1.0);
    carried.advance(tau, k * kTick);
    restarted.set_q(restarted.q());  // forces a fresh integrator
    restarted.advance(tau, k * kTick);
  }
  // Both are 1e-8-accurate solutions of the same piecewise-constant-torque problem over 0.2 s.
  EXPECT_LT((carried.q() - restarted.q()).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((carried.qdot() - restarted.qdot()).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_GT((carried.q().head(7) - home_configuration(ArmType::kKinovaGen3)).norm(), 1e-3);  // it moved
}

// RungeKutta3 and RungeKuttaMerson at accuracy 1e-8 solve the same problem: trajectories agree over 0.5 s.
TEST(Advance, IntegratorsAgree) {
  PlantSpec spec;
  spec.scene.add(CartPoleSpec());
  Plant merson(spec);
  spec.options.integrator = PlantOptions::Integrator::kRungeKutta3;
  Plant rk3(spec);
  Rng rng(kSeed + 5);
  const Eigen::VectorXd qdot0 = random_velocity(merson.nq(), rng, 0.3);
  merson.set_qdot(qdot0);
  rk3.set_qdot(qdot0);
  for (int k = 1; k <= 500; ++k) {
    const Eigen::VectorXd tau = merson.gravity_forces().head(7) + random_velocity(7, rng, 1.0);
    merson.advance(tau, k * kTick);
    rk3.advance(tau, k * kTick);
  }
  EXPECT_LT((merson.q() - rk3.q()).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((merson.qdot() - rk3.qdot()).cwiseAbs().maxCoeff(), 1e-5);
}

TEST(Advance, CloneHasSameStateAndEvolvesIndependently) {
  Plant plant(spec_for(ArmType::kKinovaGen3));
  plant.advance(Eigen::VectorXd::Constant(7, 0.5), 0.05);
  const std::unique_ptr<Plant> copy = plant.clone();
  EXPECT_EQ(copy->time(), plant.time());
  EXPECT_EQ(copy->q(), plant.q());
  EXPECT_EQ(copy->qdot(), plant.qdot());
  copy->advance(Eigen::VectorXd::Zero(7), 0.1);
  EXPECT_EQ(plant.time(), 0.05);
  EXPECT_NE(copy->q(), plant.q());
}

// Static weld: with tau = g(q) + J^T W and zero velocity the arm is in equilibrium (qddot = 0) and the weld
// carries exactly W, the wrench the arm applies to the environment. Any tau: J^T W = tau - g - M qddot.
TEST_P(BothArms, WeldReactionIsTheWrenchTheArmApplies) {
  PlantSpec spec = spec_for(GetParam());
  spec.options.weld_end_effector = true;
  Plant plant(spec);
  const Eigen::VectorXd g = plant.gravity_forces();
  const Eigen::MatrixXd J = plant.ee_jacobian();
  Vector6d wanted;
  wanted << 0.3, -0.2, 0.1, 2.0, -1.0, -10.0;  // press down with 10 N, plus some torque
  const Eigen::VectorXd tau = g + J.transpose() * wanted;
  plant.set_applied_torques(tau);
  const double scale = wanted.norm();
  EXPECT_LT((plant.weld_reaction() - wanted).norm(), kIdentityTolerance * 1e3 * scale)
      << "reaction " << plant.weld_reaction().transpose();
  EXPECT_LT(plant.forward_dynamics(tau).norm(), 1e-6);
  EXPECT_LT((plant.measurements().ee_wrench + wanted).norm(), kIdentityTolerance * 1e3 * scale);

  // Zero torques: the weld carries the arm's weight, in the sense of the static balance above.
  plant.set_applied_torques(Eigen::VectorXd::Zero(7));
  const Vector6d W = plant.weld_reaction();
  const Eigen::VectorXd qdd = plant.forward_dynamics(Eigen::VectorXd::Zero(7));
  const Eigen::VectorXd residual = J.transpose() * W - (-g - plant.mass_matrix() * qdd);
  EXPECT_LT(residual.norm(), kIdentityTolerance * 1e3 * g.norm()) << "residual " << residual.transpose();
  EXPECT_LT(W[5], 0.0);  // the hanging arm pulls the weld down

  // Holding the arm dynamically: the weld keeps the end effector in place over 0.1 s of free motion.
  const Vector6d pose0 = plant.ee_pose();
  for (int k = 1; k <= 100; ++k) plant.advance(Eigen::VectorXd::Zero(7), k * kTick);
  EXPECT_LT((plant.ee_pose().tail<3>() - pose0.tail<3>()).norm(), 1e-6);
}

TEST(Advance, RejectsBadArguments) {
  Plant plant(spec_for(ArmType::kKinovaGen3));
  testing::expect_input_error([&] { plant.advance(Eigen::VectorXd::Zero(6), 0.001); }, {"expected 7 torques"});
  testing::expect_input_error([&] { plant.advance(Eigen::VectorXd::Constant(7, NAN), 0.001); }, {"finite"});
  plant.advance(Eigen::VectorXd::Zero(7), 0.01);
  testing::expect_input_error([&] { plant.advance(Eigen::VectorXd::Zero(7), 0.005); }, {"t_end", "time()"});
  testing::expect_input_error([&] { plant.forward_dynamics(Eigen::VectorXd::Zero(8)); }, {"expected 7 torques"});
}

}  // namespace
}  // namespace mcv::models
