// Kinematics of the Simbody plant: the published end-effector poses, agreement with plain-Eigen forward
// kinematics, Jacobians against finite differences, twists, and the balance cart-pole's geometry.

#include <gtest/gtest.h>

#include "models/plant.h"
#include "reference_dynamics.h"

namespace mcv::models {
namespace {

using testing::fd_point_jacobian;
using testing::kFdTolerance;
using testing::random_configuration;

// The facts file (robots-and-scenes.md) prints poses to 5 decimals and the Panda's ready flange to ~1e-4 m
// (its x differs from exact FK by 1.3e-4 m): 1e-3 m / 1e-3 rad, as the issue asks.
constexpr double kFactsTolerance = 1e-3;
// Two exact kinematics codes (Simbody vs chained Eigen transforms) agree to round-off on a ~1 m arm.
constexpr double kRoundOff = 1e-12;
constexpr std::uint64_t kSeed = 20240603;

PlantSpec spec_for(ArmType arm, bool cart_pole = false) {
  PlantSpec spec;
  spec.arm = arm;
  if (cart_pole) spec.scene.add(CartPoleSpec());
  return spec;
}

Eigen::VectorXd with_zeros(const Eigen::VectorXd& arm_q, int nq) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(nq);
  q.head(arm_q.size()) = arm_q;
  return q;
}

// Angle of R_a^T R_b: compares orientations without rpy wrap-around.
double rotation_distance(const Vector6d& a, const Vector6d& b) {
  return rotation_log(rpy_to_rotation(a.head<3>()).transpose() * rpy_to_rotation(b.head<3>())).norm();
}

TEST(Gen3Kinematics, EndEffectorAtZeroMatchesFacts) {
  Plant plant(spec_for(ArmType::kKinovaGen3));
  plant.set_q(Eigen::VectorXd::Zero(7));
  const Vector6d pose = plant.ee_pose();
  EXPECT_NEAR(pose[3], 0.0, kFactsTolerance);
  EXPECT_NEAR(pose[4], -0.02486, kFactsTolerance);
  EXPECT_NEAR(pose[5], 1.18738, kFactsTolerance);
}

TEST(Gen3Kinematics, HomePoseMatchesFacts) {
  Plant plant(spec_for(ArmType::kKinovaGen3));
  EXPECT_TRUE(plant.q().isApprox(home_configuration(ArmType::kKinovaGen3)));
  Vector6d expected;
  expected << 1.57108, 0.0, 1.57079, 0.45660, 0.00135, 0.43363;
  const Vector6d pose = plant.ee_pose();
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(pose[i], expected[i], kFactsTolerance) << "component " << i;
  EXPECT_LT(rotation_distance(pose, expected), kFactsTolerance);
  // At home the end effector's approach (z) axis points along world x (the balance scene relies on it).
  const Eigen::Vector3d z_axis = rpy_to_rotation(pose.head<3>()).col(2);
  EXPECT_GT(z_axis.x(), 1.0 - kFactsTolerance);
}

TEST(PandaKinematics, FlangeMatchesFacts) {
  Plant plant(spec_for(ArmType::kFrankaPanda));
  EXPECT_EQ(plant.ee_frame_name(), "panda_link8");
  plant.set_q(Eigen::VectorXd::Zero(7));
  Vector6d at_zero;
  at_zero << M_PI, 0.0, 0.0, 0.088, 0.0, 0.926;
  Vector6d pose = plant.ee_pose();
  EXPECT_LT((pose.tail<3>() - at_zero.tail<3>()).norm(), kFactsTolerance);
  EXPECT_LT(rotation_distance(pose, at_zero), kFactsTolerance);

  plant.set_q(home_configuration(ArmType::kFrankaPanda));
  pose = plant.ee_pose();
  EXPECT_LT((pose.tail<3>() - Eigen::Vector3d(0.30702, 0.0, 0.59027)).norm(), kFactsTolerance);
}

class BothArms : public ::testing::TestWithParam<ArmType> {};

TEST_P(BothArms, SimbodyAgreesWithChainedTransformsOnEveryLink) {
  Plant plant(spec_for(GetParam()));
  const RobotDescription robot = load_urdf(urdf_path(GetParam()));
  Rng rng(kSeed);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = random_configuration(robot, rng);
    plant.set_q(q);
    for (const LinkFrame& link : robot.links) {
      const Eigen::Isometry3d X = robot.link_pose(link.link, q);
      const Eigen::Isometry3d Y = transform_from_pose(plant.body_pose(link.link));
      EXPECT_LT((X.translation() - Y.translation()).norm(), kRoundOff) << link.link;
      EXPECT_LT((X.linear() - Y.linear()).norm(), 1e-10) << link.link;  // rpy round trip near gimbal lock
    }
  }
}

TEST_P(BothArms, JacobiansMatchFiniteDifferences) {
  Plant plant(spec_for(GetParam()));
  const RobotDescription robot = load_urdf(urdf_path(GetParam()));
  Rng rng(kSeed + 1);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = random_configuration(robot, rng);
    plant.set_q(q);
    const Eigen::MatrixXd J = plant.ee_jacobian();
    ASSERT_EQ(J.rows(), 6);
    ASSERT_EQ(J.cols(), 7);
    const Eigen::MatrixXd J_fd = fd_point_jacobian(robot, plant.ee_frame_name(), Eigen::Vector3d::Zero(), q);
    EXPECT_LT((J - J_fd).cwiseAbs().maxCoeff(), kFdTolerance) << "J =\n" << J << "\nJ_fd =\n" << J_fd;
    // Any body, here a mid-chain link.
    const std::string link = robot.bodies[3].link;
    const Eigen::MatrixXd Jb = plant.body_jacobian(link);
    EXPECT_LT((Jb - fd_point_jacobian(robot, link, Eigen::Vector3d::Zero(), q)).cwiseAbs().maxCoeff(),
              kFdTolerance);
  }
}

TEST_P(BothArms, TwistIsJacobianTimesVelocity) {
  Plant plant(spec_for(GetParam()));
  const RobotDescription robot = load_urdf(urdf_path(GetParam()));
  Rng rng(kSeed + 2);
  std::uniform_real_distribution<double> speed(-1.0, 1.0);
  for (int trial = 0; trial < 3; ++trial) {
    plant.set_q(random_configuration(robot, rng));
    Eigen::VectorXd qdot(7);
    for (int i = 0; i < 7; ++i) qdot[i] = speed(rng);
    plant.set_qdot(qdot);
    EXPECT_LT((plant.ee_twist() - plant.ee_jacobian() * qdot).norm(), kRoundOff);
    EXPECT_LT((plant.measurements().ee_twist - plant.ee_twist()).norm(), kRoundOff);
  }
}

INSTANTIATE_TEST_SUITE_P(Arms, BothArms, ::testing::Values(ArmType::kKinovaGen3, ArmType::kFrankaPanda),
                         [](const auto& info) { return std::string(to_string(info.param)); });

// The balance scene's pole: pin at the end-effector origin, axis world x at home, upright at PolePin = 0, and a
// positive angle (right-handed about +x) tilting the tip towards -y.
TEST(CartPole, GeometryAtHome) {
  PlantSpec spec = spec_for(ArmType::kKinovaGen3, true);
  const double L = spec.scene.find<CartPoleSpec>()->pole_length;
  Plant plant(spec);
  ASSERT_EQ(plant.nq(), 8);
  const int pin = plant.joint_index("PolePin");
  EXPECT_EQ(pin, 7);
  EXPECT_FALSE(plant.joints()[pin].actuated);

  const Eigen::Isometry3d ee = transform_from_pose(plant.ee_pose());
  const Eigen::Isometry3d cart = transform_from_pose(plant.body_pose("Cart"));
  EXPECT_LT((cart.matrix() - ee.matrix()).norm(), kRoundOff);  // welded to the end-effector frame

  auto tip = [&plant, L]() {
    const Eigen::Isometry3d X = transform_from_pose(plant.body_pose("Pole"));
    return Eigen::Vector3d(X * Eigen::Vector3d(0.0, L, 0.0));  // the pole lies along the Pole frame's +y
  };
  const Eigen::Vector3d pin_point = transform_from_pose(plant.body_pose("Pole")).translation();
  EXPECT_LT((pin_point - ee.translation()).norm(), kRoundOff);
  EXPECT_LT((tip() - pin_point - Eigen::Vector3d(0.0, 0.0, L)).norm(), 1e-12);

  const double angle = 0.1;
  plant.set_q(with_zeros(home_configuration(ArmType::kKinovaGen3), 8) + angle * Eigen::VectorXd::Unit(8, pin));
  EXPECT_LT((tip() - pin_point - L * Eigen::Vector3d(0.0, -std::sin(angle), std::cos(angle))).norm(), 1e-12);

  // The pin axis is world +x: unit PolePin rate gives the pole angular velocity (1, 0, 0).
  const Eigen::MatrixXd J = plant.body_jacobian("Pole");
  EXPECT_LT((J.col(pin).head<3>() - Eigen::Vector3d::UnitX()).norm(), 1e-12);
  // Moving the cart by the arm does not move the pin (the cart's Jacobian has no PolePin column).
  EXPECT_LT(plant.body_jacobian("Cart").col(pin).norm(), kRoundOff);
}

TEST(CartPole, PoleJacobianMatchesFiniteDifferences) {
  Plant plant(spec_for(ArmType::kKinovaGen3, true));
  const double L = plant.spec().scene.find<CartPoleSpec>()->pole_length;
  Rng rng(kSeed + 3);
  std::uniform_real_distribution<double> perturb(-0.3, 0.3);
  Eigen::VectorXd q = plant.q();
  for (int i = 0; i < q.size(); ++i) q[i] += perturb(rng);
  plant.set_q(q);
  const Eigen::MatrixXd J = plant.body_jacobian("Pole");
  auto tip_at = [&](const Eigen::VectorXd& qq) {
    plant.set_q(qq);
    return Eigen::Vector3d(transform_from_pose(plant.body_pose("Pole")) * Eigen::Vector3d(0.0, L, 0.0));
  };
  auto rotation_at = [&](const Eigen::VectorXd& qq) {
    plant.set_q(qq);
    return Eigen::Matrix3d(rpy_to_rotation(plant.body_pose("Pole").head<3>()));
  };
  const Eigen::Vector3d tip0 = tip_at(q);
  const Eigen::Vector3d pin0 = transform_from_pose(plant.body_pose("Pole")).translation();
  for (int i = 0; i < q.size(); ++i) {
    const Eigen::VectorXd e = testing::kFdStep * Eigen::VectorXd::Unit(q.size(), i);
    const Eigen::Vector3d w_fd =
        rotation_log(rotation_at(q + e) * rotation_at(q - e).transpose()) / (2 * testing::kFdStep);
    const Eigen::Vector3d v_tip_fd = (tip_at(q + e) - tip_at(q - e)) / (2 * testing::kFdStep);
    // The Jacobian is of the Pole frame origin (the pin); the tip moves with v_origin + w x (tip - pin).
    const Eigen::Vector3d v_tip = J.col(i).tail<3>() + J.col(i).head<3>().cross(tip0 - pin0);
    EXPECT_LT((J.col(i).head<3>() - w_fd).norm(), kFdTolerance) << "column " << i;
    EXPECT_LT((v_tip - v_tip_fd).norm(), kFdTolerance) << "column " << i;
  }
}

TEST(Measurements, NameEveryJointAndBody) {
  PlantSpec spec = spec_for(ArmType::kKinovaGen3, true);
  spec.scene.boxes.push_back(BoxSpec{"Table", Eigen::Vector3d(0.6, 0.0, 0.0125), Eigen::Vector3d(0.5, 0.8, 0.025)});
  Plant plant(spec);
  const Measurements m = plant.measurements();
  for (int i = 1; i <= 7; ++i) {
    const std::string name = "Actuator" + std::to_string(i);
    ASSERT_EQ(m.joint_states.count(name), 1u) << name;
    EXPECT_EQ(m.joint_states.at(name).positions[0], plant.q()[i - 1]);
  }
  ASSERT_EQ(m.joint_states.count("PolePin"), 1u);
  for (const char* body : {"base_link", "bracelet_link", "end_effector_link", "Cart", "Pole", "Table"}) {
    EXPECT_EQ(m.body_poses.count(body), 1u) << body;
    EXPECT_EQ(m.body_velocities.count(body), 1u) << body;
  }
  EXPECT_EQ(m.body_poses.size(), plant.body_names().size());
  EXPECT_LT((m.body_poses.at("Table").tail<3>() - Eigen::Vector3d(0.6, 0.0, 0.0125)).norm(), kRoundOff);
  EXPECT_LT((m.ee_pose - plant.ee_pose()).norm(), kRoundOff);
  EXPECT_EQ(m.arm_position.size(), 7);
  EXPECT_EQ(m.ee_wrench, Vector6d::Zero());  // no weld, no contact
}

TEST(Spatial, RpyRoundTripIncludingGimbalLock) {
  Rng rng(kSeed + 4);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d rpy(angle(rng), angle(rng) / 2, angle(rng));
    const Eigen::Matrix3d R = rpy_to_rotation(rpy);
    EXPECT_LT((rpy_to_rotation(rotation_to_rpy(R)) - R).norm(), 1e-12);
  }
  const Eigen::Matrix3d locked = rpy_to_rotation(Eigen::Vector3d(0.3, M_PI / 2, -0.2));
  EXPECT_LT((rpy_to_rotation(rotation_to_rpy(locked)) - locked).norm(), 1e-8);
  // R = Rz(yaw) Ry(pitch) Rx(roll): a pure yaw of pi/2 maps x to y.
  EXPECT_LT((rpy_to_rotation(Eigen::Vector3d(0, 0, M_PI / 2)) * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY())
                .norm(),
            1e-15);
}

}  // namespace
}  // namespace mcv::models
