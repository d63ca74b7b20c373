// The URDF loader: fixed-link merging, prismatic and continuous joints, limits, damping, and its errors.

#include "models/urdf_loader.h"

#include <gtest/gtest.h>

#include "models/plant.h"
#include "reference_dynamics.h"

namespace mcv::models {
namespace {

using testing::expect_input_error;

const char* const kSmallRobot = R"(<?xml version="1.0"?>
<robot name="small">
  <link name="base"/>
  <link name="slide">
    <inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="2"/>
      <inertia ixx="0.01" iyy="0.02" izz="0.03" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="tip">
    <inertial><origin xyz="0.5 0 0" rpy="0 0 1.5707963267948966"/><mass value="1"/>
      <inertia ixx="0.001" iyy="0.004" izz="0.004" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="arm">
    <inertial><origin xyz="0.2 0 0" rpy="0 0 0"/><mass value="0.5"/>
      <inertia ixx="0.001" iyy="0.002" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="Slide" type="prismatic">
    <parent link="base"/><child link="slide"/>
    <origin xyz="0 0 0.5" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.3" upper="0.3" effort="100" velocity="0.5"/>
    <dynamics damping="2.0"/>
  </joint>
  <joint name="Mount" type="fixed">
    <parent link="slide"/><child link="tip"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
  </joint>
  <joint name="Spin" type="continuous">
    <parent link="tip"/><child link="arm"/>
    <origin xyz="0 0 0.1" rpy="0 1.5707963267948966 0"/><axis xyz="0 1 1"/>
    <limit effort="5" velocity="3"/>
  </joint>
</robot>)";

TEST(UrdfLoader, MergesFixedLinksAndReadsJointData) {
  const RobotDescription r = parse_urdf(kSmallRobot, "small.urdf");
  EXPECT_EQ(r.name, "small");
  EXPECT_EQ(r.root_link, "base");
  ASSERT_EQ(r.bodies.size(), 2u);
  const TreeBody& slide = r.bodies[0];
  EXPECT_EQ(slide.joint, "Slide");
  EXPECT_EQ(slide.type, JointType::kPrismatic);
  EXPECT_EQ(slide.lower, -0.3);
  EXPECT_EQ(slide.upper, 0.3);
  EXPECT_EQ(slide.velocity_limit, 0.5);
  EXPECT_EQ(slide.effort_limit, 100.0);
  EXPECT_EQ(slide.damping, 2.0);
  // "tip" (1 kg at (0.5, 0, 0.2) in slide's frame) merged into "slide" (2 kg at (0, 0, 0.1)).
  EXPECT_DOUBLE_EQ(slide.mass, 3.0);
  EXPECT_LT((slide.com - Eigen::Vector3d(0.5 / 3, 0.0, (0.2 + 0.2) / 3)).norm(), 1e-15);
  // Parallel axis: the tip's inertia rotated by pi/2 about z (ixx <-> iyy) plus both point-mass terms.
  const Eigen::Vector3d d1 = Eigen::Vector3d(0, 0, 0.1) - slide.com, d2 = Eigen::Vector3d(0.5, 0, 0.2) - slide.com;
  auto point = [](double m, const Eigen::Vector3d& d) {
    return Eigen::Matrix3d(m * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose()));
  };
  const Eigen::Matrix3d expected = Eigen::Vector3d(0.01, 0.02, 0.03).asDiagonal().toDenseMatrix() +
                                   Eigen::Vector3d(0.004, 0.001, 0.004).asDiagonal().toDenseMatrix() +
                                   point(2.0, d1) + point(1.0, d2);
  EXPECT_LT((slide.inertia_com - expected).norm(), 1e-15);

  const TreeBody& arm = r.bodies[1];
  EXPECT_EQ(arm.type, JointType::kContinuous);
  EXPECT_EQ(arm.parent, 0);
  EXPECT_TRUE(std::isinf(arm.lower) && std::isinf(arm.upper));
  EXPECT_LT((arm.axis - Eigen::Vector3d(0, 1, 1).normalized()).norm(), 1e-15);
  EXPECT_LT((arm.X_parent_joint.translation() - Eigen::Vector3d(0, 0, 0.3)).norm(), 1e-15);  // via the tip
  ASSERT_EQ(r.links.size(), 4u);
  EXPECT_EQ(r.links[r.find_link("tip")].body, 0);
}

TEST(UrdfLoader, ForwardKinematicsOfPrismaticAndRevolute) {
  const RobotDescription r = parse_urdf(kSmallRobot, "small.urdf");
  Eigen::VectorXd q(2);
  q << 0.25, 0.0;
  EXPECT_LT((r.link_pose("tip", q).translation() - Eigen::Vector3d(0.25, 0, 0.7)).norm(), 1e-15);
  // "arm" frame: rotated by pi/2 about y at the joint; then q rotates it about the joint axis (0, 1, 1)/sqrt 2.
  q << 0.0, 0.7;
  const Eigen::Isometry3d X = r.link_pose("arm", q);
  const Eigen::Matrix3d R_joint = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d expected = R_joint * Eigen::AngleAxisd(0.7, Eigen::Vector3d(0, 1, 1).normalized()).toRotationMatrix();
  EXPECT_LT((X.linear() - expected).norm(), 1e-14);
  EXPECT_LT((X.translation() - Eigen::Vector3d(0, 0, 0.8)).norm(), 1e-15);
}

TEST(UrdfLoader, RobotsLoad) {
  const RobotDescription gen3 = load_urdf(urdf_path(ArmType::kKinovaGen3));
  ASSERT_EQ(gen3.bodies.size(), 7u);
  for (int i = 0; i < 7; ++i) EXPECT_EQ(gen3.bodies[i].joint, "Actuator" + std::to_string(i + 1));
  EXPECT_EQ(gen3.bodies[0].type, JointType::kContinuous);
  EXPECT_EQ(gen3.bodies[1].upper, 2.41);
  EXPECT_EQ(gen3.bodies[6].effort_limit, 9.0);
  const RobotDescription panda = load_urdf(urdf_path(ArmType::kFrankaPanda));
  ASSERT_EQ(panda.bodies.size(), 7u);
  EXPECT_EQ(panda.bodies[3].lower, -3.0718);
  // The hand (0.73 kg) is merged into link 7 (0.35973 kg) through the flange.
  EXPECT_NEAR(panda.bodies[6].mass, 0.35973 + 0.73, 1e-12);
  EXPECT_EQ(panda.links[panda.find_link("panda_hand")].body, 6);
}

TEST(UrdfLoader, RejectsBadInput) {
  expect_input_error([] { parse_urdf("<robot name='x'><link name='a'/>", "broken.urdf"); }, {"broken.urdf"});
  expect_input_error([] { load_urdf("/nonexistent/robot.urdf"); }, {"/nonexistent/robot.urdf"});
  const std::string floating = R"(<robot name="f"><link name="a"/><link name="b"><inertial><mass value="1"/>
      <inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="free" type="floating"><parent link="a"/><child link="b"/></joint></robot>)";
  expect_input_error([&] { parse_urdf(floating, "f.urdf"); }, {"f.urdf", "\"free\"", "unsupported joint type"});
  const std::string massless = R"(<robot name="m"><link name="a"/><link name="b"/>
      <joint name="J" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint></robot>)";
  expect_input_error([&] { parse_urdf(massless, "m.urdf"); }, {"m.urdf", "\"b\"", "positive mass"});
  const RobotDescription r = parse_urdf(kSmallRobot, "small.urdf");
  expect_input_error([&] { r.link_pose("nope", Eigen::VectorXd::Zero(2)); }, {"no link named \"nope\""});
  expect_input_error([&] { r.link_pose("arm", Eigen::VectorXd::Zero(3)); }, {"expected 2 joint positions"});
}

TEST(PlantInput, BadNamesAndSizesAreInputErrors) {
  expect_input_error([] { arm_type_from_name("ur5"); }, {"\"ur5\"", "kinova_gen3", "franka_panda"});
  PlantSpec spec;
  spec.scene.add(CartPoleSpec());
  Plant plant(spec);
  expect_input_error([&] { plant.set_q(Eigen::VectorXd::Zero(7)); }, {"expected 8 positions, got 7"});
  expect_input_error([&] { plant.set_qdot(Eigen::VectorXd::Zero(9)); }, {"expected 8 velocities, got 9"});
  expect_input_error([&] { plant.body_pose("Door"); }, {"unknown body \"Door\"", "Cart", "Pole", "bracelet_link"});
  expect_input_error([&] { plant.joint_index("Hinge"); }, {"unknown joint \"Hinge\"", "Actuator1", "PolePin"});

  PlantSpec dup;
  dup.scene.boxes = {BoxSpec{"Box", Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones()},
                     BoxSpec{"Box", Eigen::Vector3d::Ones(), Eigen::Vector3d::Ones()}};
  expect_input_error([&] { Plant p(dup); }, {"\"Box\"", "used twice"});
  PlantSpec flat;
  flat.scene.boxes = {BoxSpec{"Flat", Eigen::Vector3d::Zero(), Eigen::Vector3d(1, 1, 0)}};
  expect_input_error([&] { Plant p(flat); }, {"\"Flat\"", "size"});
  PlantSpec massless;
  CartPoleSpec no_mass;
  no_mass.pole_mass = 0.0;
  massless.scene.add(no_mass);
  expect_input_error([&] { Plant p(massless); }, {"pole_mass"});
}

}  // namespace
}  // namespace mcv::models
