// The wiping board (models/scene.h WipeSpec, issue 11): the contact force model against hand-computed forces, the
// board's checks naming the field, and the real Simbody plant: the arm starts with the eraser's tip on the strip's
// start, the "Contact" sensor reads the model's force at the tip's depth and velocity, and the force reaches the
// dynamics.

#include <gtest/gtest.h>

#include "core/error.h"
#include "models/plant.h"
#include "models/scene.h"

namespace mcv::models {
namespace {

// Forces are sums of a few products of O(1e4) and O(1e-3) numbers.
constexpr double kForceTolerance = 1e-9;  // N

TEST(WipeContact, ForceMatchesHandComputedValues) {
  ContactModel c;  // k = 1e4 N/m, c = 100 N s/m, mu = 0.5, v_s = 0.01 m/s
  // Above the board: nothing.
  EXPECT_TRUE(c.force(-1e-3, Eigen::Vector3d(0, 0, -0.1)).isZero(0.0));
  // 1 mm deep at rest: k d = 10 N up, no friction.
  EXPECT_NEAR((c.force(1e-3, Eigen::Vector3d::Zero()) - Eigen::Vector3d(0, 0, 10)).norm(), 0.0, kForceTolerance);
  // Pressing further at 2 cm/s: 10 + 100 * 0.02 = 12 N.
  EXPECT_NEAR(c.force(1e-3, Eigen::Vector3d(0, 0, -0.02)).z(), 12.0, kForceTolerance);
  // Leaving faster than the spring pushes: clipped at 0 (the board never pulls).
  EXPECT_TRUE(c.force(1e-3, Eigen::Vector3d(0, 0, 0.2)).isZero(0.0));
  // Sliding at 0.1 m/s along +y, 0.5 mm deep: f_n = 5 N, friction -0.5 * 5 * tanh(10) along y.
  const Eigen::Vector3d f = c.force(5e-4, Eigen::Vector3d(0, 0.1, 0));
  EXPECT_NEAR(f.z(), 5.0, kForceTolerance);
  EXPECT_NEAR(f.y(), -2.5 * std::tanh(10.0), kForceTolerance);
  EXPECT_NEAR(f.x(), 0.0, kForceTolerance);
  // Slow diagonal slip (|v_t| = 5 mm/s = v_s / 2): the regularised friction, against the slip direction.
  const Eigen::Vector3d g = c.force(5e-4, Eigen::Vector3d(0.003, -0.004, 0));
  const double ft = 2.5 * std::tanh(0.5);
  EXPECT_NEAR(g.x(), -ft * 0.6, kForceTolerance);
  EXPECT_NEAR(g.y(), ft * 0.8, kForceTolerance);
}

TEST(WipeScene, CellsCoverTheStrip) {
  WipeSpec w;  // 0.4 m x 0.02 m strip in 1 cm cells
  const std::vector<Eigen::Vector2d> cells = w.mark_cells();
  ASSERT_EQ(cells.size(), 80u);
  EXPECT_NEAR(cells.front().x(), 0.495, 1e-12);
  EXPECT_NEAR(cells.front().y(), -0.195, 1e-12);
  EXPECT_NEAR(cells.back().x(), 0.505, 1e-12);
  EXPECT_NEAR(cells.back().y(), 0.195, 1e-12);
}

void expect_problem(WipeSpec w, const std::string& message) {
  try {
    w.validate();
    FAIL() << "expected " << message;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
  }
}

TEST(WipeScene, BadFieldsAreNamed) {
  WipeSpec w;
  w.contact.stiffness = -5;
  expect_problem(w, "scene.wipe.contact_stiffness: expected a positive number (N/m), found -5");
  w = WipeSpec();
  w.marks_y_end = 0.5;
  expect_problem(w, "scene.wipe.marks_y_end: expected the strip of marks on the board [0.25, 0.75] x [-0.4, 0.4] m");
  w = WipeSpec();
  w.board_x = 0.0;
  w.marks_x = 0.0;
  expect_problem(w, "scene.wipe.board_x: expected the board clear of the arm's base");
  w = WipeSpec();
  w.contact.friction = 7;
  expect_problem(w, "scene.wipe.friction: expected a number in [0, 5], found 7");
}

PlantSpec wipe_plant(const WipeSpec& w) {
  PlantSpec spec;
  spec.scene.add(w);
  return spec;
}

TEST(WipePlant, TheEraserStartsOnTheStripAndTheSensorReadsTheContact) {
  const WipeSpec w;
  Plant plant(wipe_plant(w));
  plant.set_q(plant.start_arm_configuration());
  const Vector6d tip = plant.body_pose("Eraser");
  EXPECT_NEAR((tip.tail<3>() - Eigen::Vector3d(w.marks_x, w.marks_y_start, w.board_height)).norm(), 0.0, 1e-8);
  EXPECT_LT(plant.wrench("Contact").norm(), 1e-3);  // touching, not pressing (IK residual only)

  // Push the tip 2 mm into the board and move it at (0.05, 0.1, -0.01) m/s: a least-squares joint step.
  const Eigen::MatrixXd J = plant.body_jacobian("Eraser").bottomRows(3);
  const Eigen::MatrixXd Jp = J.completeOrthogonalDecomposition().pseudoInverse();
  plant.set_q(plant.q() + Jp * Eigen::Vector3d(0, 0, -0.002));
  plant.set_qdot(Jp * Eigen::Vector3d(0.05, 0.1, -0.01));
  const Eigen::Vector3d p = plant.body_pose("Eraser").tail<3>();
  const Eigen::Vector3d v = plant.body_velocity("Eraser").tail<3>();
  const double depth = w.board_height - p.z();
  EXPECT_NEAR(depth, 0.002, 5e-5);  // the step is first order
  const Vector6d sensed = plant.wrench("Contact");
  const Eigen::Vector3d expected = w.contact.force(depth, v);
  EXPECT_NEAR((sensed.tail<3>() - expected).norm(), 0.0, 1e-9);
  EXPECT_GT(expected.z(), 20.0);  // ~ 1e4 * 0.002 + 100 * 0.01 = 21 N
  // About the end-effector origin: the force acts eraser_offset below it along the approach axis.
  const Eigen::Vector3d r = p - plant.ee_pose().tail<3>();
  EXPECT_NEAR(r.norm(), w.eraser_offset, 1e-12);
  EXPECT_NEAR((sensed.head<3>() - r.cross(expected)).norm(), 0.0, 1e-9);
  // The sensor is part of measured_ee_wrench.
  EXPECT_NEAR((plant.measurements().ee_wrench - sensed).norm(), 0.0, 1e-9);

  // The dynamics feel it: qddot with contact minus qddot without is M^-1 J_tip' f.
  WipeSpec away = w;  // the same arm and start, a contact too soft to matter (1e-12 N/m, no damping)
  away.contact.stiffness = 1e-12;
  away.contact.damping = 0.0;
  Plant free(wipe_plant(away));
  free.set_state(plant.q(), plant.qdot());
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(plant.n_arm());
  const Eigen::VectorXd diff = plant.forward_dynamics(tau) - free.forward_dynamics(tau);
  const Eigen::MatrixXd J_now = plant.body_jacobian("Eraser").bottomRows(3);
  const Eigen::VectorXd predicted = plant.mass_matrix().ldlt().solve(J_now.transpose() * expected);
  EXPECT_NEAR((diff - predicted).norm(), 0.0, 1e-6 * predicted.norm());
}

}  // namespace
}  // namespace mcv::models
