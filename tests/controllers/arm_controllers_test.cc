// Arm controllers on the real Simbody plant: saturation, and the pose/force controller's force with the end
// effector welded in place (read from the weld's reaction), for the Gen3 and the Panda.

#include <gtest/gtest.h>

#include "controllers/arm_controllers.h"
#include "core/error.h"

namespace mcv::controllers {
namespace {

TEST(ArmControllers, TorquesSaturateAtEffortLimitsAndSayWhich) {
  const ArmModel model = setup_arm_model("kinova_gen3");
  const IdentityController c(model);
  EXPECT_EQ(c.effort_limits(), (Eigen::VectorXd(7) << 39, 39, 39, 39, 9, 9, 9).finished());
  Eigen::VectorXd tau(7);
  tau << 50, -10, 0, -39.5, 9, -20, 1;
  const ControllerOutput out = c.compute({}, {{"tau", tau}}, {}, nullptr);
  const Eigen::VectorXd expect = (Eigen::VectorXd(7) << 39, -10, 0, -39, 9, -9, 1).finished();
  EXPECT_EQ(out.outputs.at("tau"), expect);
  EXPECT_EQ(out.saturated, (std::vector<bool>{true, false, false, true, false, true, false}));
  EXPECT_TRUE(out.any_saturated());
}

TEST(ArmControllers, JointStiffnessSaturatesFarFromTarget) {
  const ArmModel model = setup_arm_model("kinova_gen3");
  const JointStiffnessController c(model, {Eigen::VectorXd::Constant(7, 1000.0), Eigen::VectorXd::Zero(7)});
  models::Plant plant{models::PlantSpec{}};
  const models::Measurements y = plant.measurements();
  auto ws = c.make_workspace();
  Eigen::VectorXd target = y.arm_position;
  target[0] += 1.0;  // 1000 N m requested on joint 1
  const ControllerOutput out = c.compute(y, {{"q_desired", target}}, {}, ws.get());
  EXPECT_DOUBLE_EQ(out.outputs.at("tau")[0], 39.0);
  EXPECT_TRUE(out.saturated[0]);
}

TEST(ArmControllers, DefaultJointGainsAreSampledDataSafe) {
  const JointStiffnessController c(setup_arm_model("kinova_gen3"));
  models::Plant plant{models::PlantSpec{}};
  const Eigen::VectorXd I = plant.mass_matrix().diagonal();
  for (int i = 0; i < 7; ++i) EXPECT_LT(c.damping()[i] * 1e-3 / I[i], 0.1) << "joint " << i;
}

TEST(ArmControllers, DampedInverseIsTheInverseWhenWellConditioned) {
  Eigen::Matrix3d G;
  G << 4, 1, 0, 1, 3, 0.5, 0, 0.5, 2;
  EXPECT_LT((damped_inverse(G, 1e-6) * G - Eigen::Matrix3d::Identity()).norm(), 1e-9);
  // Singular: stays bounded and acts as the pseudo-inverse on the range.
  const Eigen::Matrix2d S = Eigen::Vector2d(1.0, 0.0).asDiagonal();
  const Eigen::MatrixXd Si = damped_inverse(S, 1e-3);
  EXPECT_NEAR(Si(0, 0), 1.0, 1e-5);
  EXPECT_DOUBLE_EQ(Si(1, 1), 0.0);
}

TEST(ArmControllers, ArgumentAndMeasurementErrors) {
  const ArmModel model = setup_arm_model("kinova_gen3");
  EXPECT_THROW(PoseForceController(model, Eigen::VectorXd::Zero(5)), InputError);
  EXPECT_THROW(PoseForceController(model, (Eigen::VectorXd(6) << 0, 0, 0, 0, 2, 0).finished()), InputError);
  EXPECT_THROW(JointStiffnessController(model, {Eigen::VectorXd::Zero(3), Eigen::VectorXd()}), InputError);
  const PoseForceController c(model, Eigen::VectorXd::Zero(6));
  auto ws = c.make_workspace();
  models::Measurements y;  // no arm state
  EXPECT_THROW(c.compute(y, {{"target_pose", Eigen::VectorXd::Zero(6)}}, {}, ws.get()), InputError);
  const ArmModel with_pole = setup_arm_with_objects_model("kinova_gen3", [] {
    models::SceneSpec s;
    s.add(models::CartPoleSpec());
    return s;
  }());
  const PoseForceController c2(with_pole, Eigen::VectorXd::Zero(6));
  auto ws2 = c2.make_workspace();
  models::Plant arm_only{models::PlantSpec{}};
  try {  // the model has PolePin, the measurements do not
    c2.compute(arm_only.measurements(), {{"target_pose", arm_only.ee_pose()}}, {}, ws2.get());
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("PolePin"), std::string::npos) << e.what();
  }
}

// Issue 3: with the end effector welded in place, the pose/force controller applies the commanded wrench.
constexpr double kForceTolerance = 0.05;  // relative, of the commanded wrench's norm

struct WeldCase {
  models::ArmType arm;
  Vector6d mask;
  Vector6d wrench;
};

class WeldedForce : public ::testing::TestWithParam<WeldCase> {};

TEST_P(WeldedForce, ReactionMatchesCommandOnForceAxes) {
  const WeldCase& wc = GetParam();
  models::PlantSpec spec;
  spec.arm = wc.arm;
  spec.options.weld_end_effector = true;
  models::Plant plant(spec);
  const PoseForceController c(setup_arm_model(models::to_string(wc.arm)), wc.mask);
  auto ws = c.make_workspace();
  const Vector6d target = plant.ee_pose();
  constexpr double T = 1e-3;
  ControllerOutput out;
  for (int k = 0; k < 300; ++k) {  // 0.3 s at 1 kHz: null-space motion damped out
    out = c.compute(plant.measurements(), {{"target_pose", target}, {"wrench", wc.wrench}}, {}, ws.get());
    plant.advance(out.outputs.at("tau"), (k + 1) * T);
  }
  EXPECT_FALSE(out.any_saturated());
  const Vector6d reaction = plant.weld_reaction();
  const Vector6d commanded = wc.mask.cwiseProduct(wc.wrench);
  const Vector6d on_force_axes = wc.mask.cwiseProduct(reaction);
  EXPECT_LT((on_force_axes - commanded).norm(), kForceTolerance * commanded.norm())
      << "reaction " << reaction.transpose() << "\ncommanded " << commanded.transpose();
}

Vector6d v6(double a, double b, double c, double d, double e, double f) {
  return (Vector6d() << a, b, c, d, e, f).finished();
}

// velocity_weighted_redundancy = 1: the same end-effector acceleration as the dynamically consistent resolution,
// with the joint accelerations the velocity-limit-weighted least-norm ones, J_W (J qddot): the light wrist joints
// that the inertia-weighted resolution moves most no longer carry the motion alone. At rest (qdot = 0, so the
// null-space damping term is zero and J qddot is the end effector's acceleration), on the plant the model is.
class VelocityWeighted : public ::testing::TestWithParam<models::ArmType> {};

TEST_P(VelocityWeighted, SameEndEffectorAccelerationSharedByVelocityLimits) {
  constexpr double kExact = 1e-8;  // relative: model and plant are the same URDF, the difference is round-off
  const ArmModel model = setup_arm_model(models::to_string(GetParam()));
  models::PlantSpec spec;
  spec.arm = GetParam();
  models::Plant plant{spec};
  const models::Measurements y = plant.measurements();
  const Eigen::VectorXd mask = v6(0, 0, 0, 0, 1, 0);
  const PortValues inputs = {{"target_pose", y.ee_pose}, {"wrench", v6(0, 0, 0, 0, 6, 0)}};
  PoseForceGains weighted;
  weighted.velocity_weighted_redundancy = 1.0;
  const PoseForceController plain(model, mask), shared(model, mask, weighted);
  auto qddot_of = [&](const PoseForceController& c) {
    auto ws = c.make_workspace();
    return plant.forward_dynamics(c.compute(y, inputs, {}, ws.get()).outputs.at("tau"));
  };
  const Eigen::VectorXd a0 = qddot_of(plain), a1 = qddot_of(shared);
  const Eigen::MatrixXd J = plant.ee_jacobian();
  EXPECT_LT((J * a1 - J * a0).norm(), kExact * (J * a0).norm()) << (J * a0).transpose() << "\n" << (J * a1).transpose();
  Eigen::VectorXd lim(7);
  for (int i = 0; i < 7; ++i) lim[i] = plant.joints()[i].velocity_limit;
  const Eigen::MatrixXd WinvJt = lim.cwiseAbs2().asDiagonal() * J.transpose();
  const Eigen::VectorXd least = WinvJt * (J * WinvJt).ldlt().solve(J * a0);
  EXPECT_LT((a1 - least).norm(), 1e-6 * least.norm()) << a1.transpose() << "\n" << least.transpose();
  // The plain resolution is a different one, with a larger limit-weighted norm.
  EXPECT_GT((a0 - least).norm(), 0.05 * least.norm());
  EXPECT_LT(a1.cwiseQuotient(lim).norm(), a0.cwiseQuotient(lim).norm());
}

TEST(VelocityWeighted, ArgumentMustBeZeroOrOne) {
  PoseForceGains g;
  g.velocity_weighted_redundancy = 0.5;
  EXPECT_THROW(PoseForceController(setup_arm_model("kinova_gen3"), Eigen::VectorXd::Zero(6), g), InputError);
}

INSTANTIATE_TEST_SUITE_P(Arms, VelocityWeighted,
                         ::testing::Values(models::ArmType::kKinovaGen3, models::ArmType::kFrankaPanda));

INSTANTIATE_TEST_SUITE_P(
    Arms, WeldedForce,
    ::testing::Values(
        // Pressing down (the wipe task's wrench), other axes pose-controlled; off-axis entries of the command ignored.
        WeldCase{models::ArmType::kKinovaGen3, v6(0, 0, 0, 0, 0, 1), v6(0.3, 0, 0, 4, 0, -10)},
        WeldCase{models::ArmType::kFrankaPanda, v6(0, 0, 0, 0, 0, 1), v6(0.3, 0, 0, 4, 0, -10)},
        // Force along y only (the balance task's axis).
        WeldCase{models::ArmType::kKinovaGen3, v6(0, 0, 0, 0, 1, 0), v6(0, 0, 0, 0, 6, 0)},
        WeldCase{models::ArmType::kFrankaPanda, v6(0, 0, 0, 0, 1, 0), v6(0, 0, 0, 0, 6, 0)},
        // A full wrench on every axis.
        WeldCase{models::ArmType::kKinovaGen3, Vector6d::Ones(), v6(0.5, -0.3, 0.2, 5, -3, 8)},
        WeldCase{models::ArmType::kFrankaPanda, Vector6d::Ones(), v6(0.5, -0.3, 0.2, 5, -3, 8)}));

}  // namespace
}  // namespace mcv::controllers
