// The door scene (models/scene.h) on the real Simbody plant: the hinge force model against hand-computed values,
// the Simbody hinge element against the model (through forward dynamics), the grasp bushing against a
// hand-computed wrench, the inverse-kinematics start at the handle, the door swinging open under a handle force
// in the expected direction, and bad door parameters named by field.

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "models/ik.h"
#include "models/plant.h"
#include "models/spatial.h"

namespace mcv::models {
namespace {

// The hand computations below carry 4-6 significant digits of tanh/exp values: 1e-9 N m absolute is round-off
// of the double evaluation, far below them.
constexpr double kModelTolerance = 1e-9;

PlantSpec door_plant(const DoorSpec& door) {
  PlantSpec spec;
  spec.scene.add(door);
  spec.options.integrator = PlantOptions::Integrator::kRungeKutta3;
  spec.options.integrator_accuracy = 1e-6;
  spec.options.max_step = 1e-3;
  return spec;
}

TEST(HingeModel, MatchesHandComputedTorques) {
  const HingeModel h;  // the facts: k_ts 1.5, q_s0 -1.5, k_df 3, qd0 0.001, static 2, viscous 1, catch 15 / 0.02
  // At rest in the open range (q = 0.5 rad, qd = 0): spring only, -1.5 (0.5 + 1.5) = -3 N m; friction tanh(0) = 0.
  EXPECT_NEAR(h.torque(0.5, 0.0), -3.0, kModelTolerance);
  // Opening at 0.2 rad/s at q = 1.0: spring -1.5 * 2.5 = -3.75; tanh(200) = 1, Stribeck exp(-(0.2/0.01)^2) = e^-400
  // ~ 0: dynamic -3; viscous -0.2. Total -6.95 N m.
  EXPECT_NEAR(h.torque(1.0, 0.2), -6.95, kModelTolerance);
  // Closing at -0.2 rad/s at q = 1.0: spring -3.75, friction +3 + 0.2: -0.55 N m.
  EXPECT_NEAR(h.torque(1.0, -0.2), -0.55, kModelTolerance);
  // Creeping at qd0 = 0.001 rad/s, q = 1.0: tanh(1) = 0.761594156, exp(-(0.1)^2) = 0.990049834;
  // friction -(3 + 2 * 0.990049834) * 0.761594156 - 0.001 = -3.793815, spring -3.75: -7.543815 N m.
  const double creep = -(3.0 + 2.0 * std::exp(-0.01)) * std::tanh(1.0) - 0.001;
  EXPECT_NEAR(creep, -3.793815, 1e-6);
  EXPECT_NEAR(h.torque(1.0, 0.001), -3.75 + creep, kModelTolerance);
  // Inside the catch (q = 0.01 < 0.8 * 0.02), at rest: spring -1.5 * 1.51 = -2.265, catch -15: -17.265 N m.
  EXPECT_NEAR(h.torque(0.01, 0.0), -17.265, kModelTolerance);
  // Half-way through the catch's release (q = 0.018): smoothstep(0.5) = 0.5, catch -7.5; spring -1.5 * 1.518.
  EXPECT_NEAR(h.latch(0.018), -7.5, kModelTolerance);
  EXPECT_NEAR(h.torque(0.018, 0.0), -7.5 - 2.277, kModelTolerance);
  // Past the catch (q = 0.03): spring only.
  EXPECT_NEAR(h.torque(0.03, 0.0), -1.5 * 1.53, kModelTolerance);
  // Pressed 1 mrad into the frame, at rest: stop +1e4 * 1e-3 = 10, catch -15, spring -1.5 * 1.499.
  EXPECT_NEAR(h.torque(-1e-3, 0.0), 10.0 - 15.0 - 2.2485, kModelTolerance);
  // Breakaway: at rest the static excess adds to the dynamic level, 5 N m at |qd| >> qd0 but << Stribeck rate.
  EXPECT_NEAR(h.friction(0.0001) / std::tanh(0.1), -(3.0 + 2.0 * std::exp(-1e-4)) - 1e-4 / std::tanh(0.1),
              kModelTolerance);
}

TEST(DoorPlant, ArmStartsWithTheGripperOnTheHandle) {
  DoorSpec door;
  door.radius = 0.45;
  Plant plant(door_plant(door));
  ASSERT_EQ(plant.nq(), 8);
  EXPECT_EQ(plant.joints()[7].name, "DoorHinge");
  EXPECT_FALSE(plant.joints()[7].actuated);
  const Eigen::VectorXd q0 = plant.start_arm_configuration();
  EXPECT_TRUE(plant.q().head(7).isApprox(q0));
  // IK tolerance 1e-9 m / rad (models/ik.h). The fingers (grasp_offset 0.14 m along the approach axis) on the
  // handle, the approach axis towards the door, the end effector's y axis up (the home pose's orientation).
  const Vector6d ee = plant.ee_pose();
  const Eigen::Matrix3d R = rpy_to_rotation(ee.head<3>());
  EXPECT_NEAR((R.col(2) - Eigen::Vector3d::UnitX()).norm(), 0.0, 1e-8);
  EXPECT_NEAR((R.col(1) - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-8);
  EXPECT_NEAR((ee.tail<3>() + 0.14 * R.col(2) - Eigen::Vector3d(0.8, 0.2, 0.5)).norm(), 0.0, 1e-8);
  const Vector6d handle = plant.body_pose("Handle");
  EXPECT_NEAR((handle.head<3>() - ee.head<3>()).norm(), 0.0, 1e-8);
  EXPECT_NEAR((handle.tail<3>() - Eigen::Vector3d(0.8, 0.2, 0.5)).norm(), 0.0, 1e-12);
  // Away from the wrist singularity (q6 = 0) and the stretched elbow (q4 = 0).
  EXPECT_GT(std::abs(q0[5]), 0.3);
  EXPECT_GT(std::abs(q0[3]), 1.0);
  // The hinge at (0.8, 0.2 - r): with the door a quarter open the handle is r along -x from it. No frame sits on
  // the hinge (a body pose there would tell designers the radius they are told only as a range).
  EXPECT_THROW(plant.body_pose("Door"), InputError);
  {
    Plant turned(door_plant(door));
    Eigen::VectorXd q = turned.q();
    q[7] = M_PI / 2;
    turned.set_q(q);
    EXPECT_NEAR((turned.body_pose("Handle").tail<3>() - Eigen::Vector3d(0.8 - 0.45, 0.2 - 0.45, 0.5)).norm(), 0.0,
                1e-12);
  }
  // Arm joints inside their limits.
  for (int i = 0; i < 7; ++i) {
    const JointInfo& j = plant.joints()[i];
    EXPECT_GT(q0[i], j.lower);
    EXPECT_LT(q0[i], j.upper);
  }
  // The bushing is at rest: no grasp wrench (beyond the IK residual times 2e4 N/m).
  EXPECT_LT(plant.wrench("Grasp").norm(), 1e-3);
  EXPECT_EQ(plant.wrench_sensor_names(), std::vector<std::string>{"Grasp"});
  EXPECT_THROW(plant.wrench("Grip"), InputError);
}

TEST(DoorPlant, HingeElementInSimbodyMatchesTheModel) {
  DoorSpec door;
  door.grasped = false;
  door.radius = 0.4;
  Plant plant(door_plant(door));
  // A free door about a vertical hinge: I qddot = tau_hinge (gravity has no moment about a vertical axis). Slab
  // inertia about the hinge: m (t^2 + w^2) / 12 + m (w / 2)^2 with w = radius + margin = 0.45 m.
  const double w = 0.45, t = 0.016, m = 1.0;
  const double I = m * (t * t + w * w) / 12 + m * w * w / 4;
  const int hinge = plant.joint_index("DoorHinge");
  for (const auto& [q, qd] : std::vector<std::pair<double, double>>{{0.5, 0.0}, {1.0, 0.2}, {0.01, 0.0},
                                                                    {1.0, -0.001}, {-1e-3, 0.05}}) {
    Eigen::VectorXd x = plant.q(), v = Eigen::VectorXd::Zero(plant.nq());
    x[hinge] = q;
    v[hinge] = qd;
    plant.set_state(x, v);
    const Eigen::VectorXd qddot = plant.forward_dynamics(plant.gravity_forces().head(7));
    EXPECT_NEAR(qddot[hinge] * I, door.hinge.torque(q, qd), 1e-9 * std::max(1.0, std::abs(door.hinge.torque(q, qd))))
        << "q = " << q << ", qd = " << qd;
  }
}

TEST(DoorPlant, BushingWrenchMatchesHandComputedForce) {
  DoorSpec door;
  door.radius = 0.4;
  Plant plant(door_plant(door));
  // Open the door by delta with the arm held where it started: the handle moves by
  // r (-sin delta, cos delta - 1, 0) and turns by delta about world z. With grasp frame F = the end effector
  // (y up, z along world x), that turn is a rotation about F's y axis only: bushing angles (0, delta, 0), so the
  // gripper feels the torque k_r delta about world z and the force k_t dp; the force acts along dp, which is
  // also the arm from F to the handle, so shifting it to F adds no moment. The sensor reads about the end-
  // effector origin, 0.14 m behind F along world x: plus (0.14 x) x f.
  const double delta = 0.01, r = 0.4;
  const Eigen::Vector3d dp(-r * std::sin(delta), r * (std::cos(delta) - 1.0), 0.0);
  Eigen::VectorXd q = plant.q();
  q[plant.joint_index("DoorHinge")] = delta;
  plant.set_state(q, Eigen::VectorXd::Zero(plant.nq()));
  const Vector6d w = plant.wrench("Grasp");
  const double kr = door.grasp_rotational_stiffness, kt = door.grasp_translational_stiffness;
  // 1e-6 relative: the IK residual (1e-9 m against a 4 mm offset) and round-off.
  EXPECT_NEAR((w.tail<3>() - kt * dp).norm(), 0.0, 1e-6 * kt * dp.norm());
  const Eigen::Vector3d offset = 0.14 * Eigen::Vector3d::UnitX();
  EXPECT_NEAR((w.head<3>() - kr * delta * Eigen::Vector3d::UnitZ() - offset.cross(kt * dp)).norm(), 0.0,
              1e-6 * (kr * delta + offset.norm() * kt * dp.norm()));
  // The same wrench is what the end effector measures.
  EXPECT_NEAR((plant.measurements().ee_wrench - w).norm(), 0.0, 1e-12);
  // Damping: the door turning at rate omega adds c_t v at the handle (v = r omega along -x at delta ~ 0) and
  // c_r omega about z, plus the moment of that force about F (it acts at the handle, dp from F).
  Eigen::VectorXd v = Eigen::VectorXd::Zero(plant.nq());
  const double omega = 0.1;
  v[plant.joint_index("DoorHinge")] = omega;
  plant.set_state(q, v);
  const Vector6d wd = plant.wrench("Grasp") - w;
  const Eigen::Vector3d handle_velocity = omega * Eigen::Vector3d(-r * std::cos(delta), -r * std::sin(delta), 0.0);
  EXPECT_NEAR((wd.tail<3>() - door.grasp_translational_damping * handle_velocity).norm(), 0.0, 1e-6 * 4.0);
  const Eigen::Vector3d damping_force = door.grasp_translational_damping * handle_velocity;
  EXPECT_NEAR(wd[2], door.grasp_rotational_damping * omega + (dp + offset).cross(damping_force)[2], 1e-6);
}

// Torques that hold the arm against gravity and push the end effector with force f (world), J^T [0; f].
Eigen::VectorXd push(const Plant& plant, const Eigen::Vector3d& f) {
  const Eigen::MatrixXd J = plant.ee_jacobian().leftCols(7);
  return plant.gravity_forces().head(7) + J.bottomRows(3).transpose() * f;
}

double swing(const Eigen::Vector3d& force, double seconds) {
  DoorSpec door;
  door.radius = 0.5;
  Plant plant(door_plant(door));
  const int hinge = plant.joint_index("DoorHinge");
  for (int k = 0; k < static_cast<int>(seconds * 1000); ++k) plant.advance(push(plant, force), plant.time() + 1e-3);
  return plant.q()[hinge];
}

TEST(DoorPlant, SwingsOpenUnderAPullOnTheHandle) {
  // At the closed door the handle opens along -x (anticlockwise about the hinge seen from above). A 60 N pull
  // gives 30 N m at r = 0.5 m, beyond catch (15) + spring (2.25) + breakaway (5): the door opens. Pushing (+x)
  // presses it into the frame: it stays at the stop (within its 1e4 N m/rad compliance).
  const double opened = swing(Eigen::Vector3d(-60.0, 0.0, 0.0), 0.3);
  EXPECT_GT(opened, 0.05);
  const double pushed = swing(Eigen::Vector3d(60.0, 0.0, 0.0), 0.3);
  EXPECT_LT(pushed, 0.0);
  EXPECT_GT(pushed, -0.01);
  // Below breakaway (20 N: 10 N m < 22.25 N m) the latch holds.
  EXPECT_LT(swing(Eigen::Vector3d(-20.0, 0.0, 0.0), 0.3), 0.8 * 0.02);
}

void expect_field_error(const DoorSpec& door, const std::string& field) {
  try {
    door.validate();
    ADD_FAILURE() << "no error for " << field;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
  PlantSpec spec;
  spec.scene.add(door);
  try {
    Plant p(spec);
    ADD_FAILURE() << "the plant accepted a bad " << field;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(DoorPlant, BadParametersNameTheField) {
  DoorSpec negative_mass;
  negative_mass.mass = -1.0;
  expect_field_error(negative_mass, "scene.door.mass: expected a number in (0, 1000] (kg), found -1");
  DoorSpec outside;
  outside.radius = 0.6;
  expect_field_error(outside, "scene.door.radius: expected the true radius inside the stated range [0.3, 0.5] m");
  DoorSpec no_friction_rate;
  no_friction_rate.hinge.friction_rate = 0.0;
  expect_field_error(no_friction_rate, "scene.door.friction_rate");
  DoorSpec unreachable;
  unreachable.handle_x = 1.8;
  PlantSpec spec;
  spec.scene.add(unreachable);
  EXPECT_THROW(Plant p(spec), InputError);
}

TEST(DoorPlant, ExplicitIntegratorsRefuseTheBushingState) {
  PlantSpec spec = door_plant(DoorSpec());
  spec.options.integrator = PlantOptions::Integrator::kExplicitHeun;
  spec.options.fixed_step = 1e-3;
  EXPECT_THROW(Plant p(spec), InputError);
}

}  // namespace
}  // namespace mcv::models
