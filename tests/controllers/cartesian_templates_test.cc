// CartesianInterpolationController (the path: end poses, the twist as the path's time derivative, bad arguments)
// and the behaviour of CartesianStiffnessController on the real Simbody plant: the stiffness and the damping seen
// at the end effector are the controller's arguments, and its null-space posture spring does not move the end
// effector.

#include <gtest/gtest.h>

#include "controllers/arm_controllers.h"
#include "controllers/path_controllers.h"
#include "controllers/pose_math.h"
#include "core/error.h"
#include "models/spatial.h"

namespace mcv::controllers {
namespace {

Vector6d v6(double a, double b, double c, double d, double e, double f) {
  return (Vector6d() << a, b, c, d, e, f).finished();
}

// Pose and twist at time t (through compute, the way a control system calls it).
void path_at(const CartesianInterpolationController& c, double t, Vector6d& pose, Vector6d& twist, double& s) {
  models::Measurements y;
  y.time = t;
  const ControllerOutput out = c.compute(y, {}, {}, nullptr);
  pose = out.outputs.at("pose");
  twist = out.outputs.at("twist");
  s = out.outputs.at("progress")[0];
}

// The twist equals the central difference of the pose path (rotation vector between the poses at t +- h).
void expect_twist_is_the_derivative(const CartesianInterpolationController& c, double t) {
  constexpr double h = 1e-6, kTol = 1e-6;  // central difference error O(h^2) ~ 1e-12 on paths of unit scale
  Vector6d p, w, pa, wa, pb, wb;
  double s = 0;
  path_at(c, t, p, w, s);
  path_at(c, t + h, pa, wa, s);
  path_at(c, t - h, pb, wb, s);
  const Vector6d diff = pose_error(pa, pb) / (2 * h);
  EXPECT_LT((diff - w).norm(), kTol * std::max(1.0, w.norm())) << "t " << t << "\n" << diff.transpose() << "\n" << w.transpose();
}

TEST(CartesianInterpolation, ArcTurnsTheStartPoseAboutTheAxis) {
  CartesianPath path;
  path.center = Eigen::Vector3d(0.8, -0.2, 0.5);  // a hinge 0.4 m from the handle
  path.start_pose = v6(M_PI / 2, 0, M_PI / 2, 0.66, 0.2, 0.5);
  path.angle = M_PI / 2;
  path.duration = 4.0;
  path.start_time = 0.5;
  const CartesianInterpolationController c(path);
  Vector6d p, w;
  double s = 0;
  path_at(c, 0.2, p, w, s);  // before start_time: the start pose, at rest
  EXPECT_LT(pose_error(p, path.start_pose).norm(), 1e-12);
  EXPECT_EQ(w.norm(), 0.0);
  EXPECT_EQ(s, 0.0);
  path_at(c, 10.0, p, w, s);  // after the end: turned by 90 degrees about z through the center
  EXPECT_EQ(s, 1.0);
  EXPECT_EQ(w.norm(), 0.0);
  // The start's offset from the center (-0.14, 0.4, 0) turned by +90 degrees about z: (-0.4, -0.14, 0).
  EXPECT_LT((p.tail<3>() - (path.center + Eigen::Vector3d(-0.4, -0.14, 0.0))).norm(), 1e-12) << p.transpose();
  const Eigen::Matrix3d R = rotation_from_rpy(p[0], p[1], p[2]);
  const Eigen::Matrix3d R0 = rotation_from_rpy(M_PI / 2, 0, M_PI / 2);
  EXPECT_LT((R - Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R0).norm(), 1e-12);
  path_at(c, 2.5, p, w, s);  // half way in time: half the turn (a symmetric profile)
  EXPECT_NEAR(s, 0.5, 1e-12);
  for (double t : {0.7, 1.9, 2.5, 4.1}) expect_twist_is_the_derivative(c, t);
}

TEST(CartesianInterpolation, WaypointsAreVisitedInOrderWithEachProfile) {
  for (const char* profile : {"linear", "cosine", "minimum_jerk"}) {
    CartesianPath path;
    path.waypoints.resize(3, 6);
    path.waypoints.row(0) = v6(0, 0, 0, 0.5, 0.0, 0.3).transpose();
    path.waypoints.row(1) = v6(0.2, -0.1, 0.5, 0.6, 0.1, 0.3).transpose();
    path.waypoints.row(2) = v6(0.4, 0.1, 1.0, 0.6, 0.3, 0.4).transpose();
    path.duration = 2.0;
    path.profile = profile;
    const CartesianInterpolationController c(path);
    Vector6d p, w;
    double s = 0;
    for (int k = 0; k < 3; ++k) {
      // The time at which the progress reaches k / 2 (by bisection: the profile is monotone).
      double lo = 0, hi = 2.0;
      for (int it = 0; it < 200; ++it) {
        const double mid = 0.5 * (lo + hi);
        path_at(c, mid, p, w, s);
        (s < 0.5 * k ? lo : hi) = mid;
      }
      path_at(c, hi, p, w, s);
      EXPECT_LT(pose_error(p, path.waypoints.row(k).transpose()).norm(), 1e-9) << profile << " waypoint " << k;
    }
    for (double t : {0.3, 0.7, 1.3, 1.8}) expect_twist_is_the_derivative(c, t);
    // The profile's speed at the ends: zero for cosine and minimum jerk.
    path_at(c, 1e-9, p, w, s);
    if (std::string(profile) != "linear") {
      EXPECT_LT(w.norm(), 1e-6) << profile;
    }
  }
}

// Profile "knots": progress k / m at start_time + knot_times[k] exactly, monotone between the knots (the
// interpolation never turns back, even across a slow knot between fast ones), at rest at both ends, and the twist
// still the path's exact time derivative.
TEST(CartesianInterpolation, KnotsReachEachProgressAtItsTimeMonotonicallyFromRestToRest) {
  CartesianPath path;
  path.center = Eigen::Vector3d(0.8, -0.2, 0.5);
  path.start_pose = v6(M_PI / 2, 0, M_PI / 2, 0.66, 0.2, 0.5);
  path.angle = 1.7;
  path.start_time = 0.2;
  path.profile = "knots";
  path.knot_times = (Eigen::VectorXd(6) << 0, 0.5, 0.6, 2.5, 2.7, 3.0).finished();  // uneven on purpose
  path.duration = 3.0;
  const CartesianInterpolationController c(path);
  double s = 0, s_dot = 0, last = -1;
  for (Eigen::Index k = 0; k < path.knot_times.size(); ++k) {
    c.progress(path.start_time + path.knot_times[k], s, s_dot);
    EXPECT_NEAR(s, static_cast<double>(k) / 5.0, 1e-12) << "knot " << k;
  }
  for (int i = 0; i <= 3000; ++i) {
    c.progress(path.start_time + 3.0 * i / 3000.0, s, s_dot);
    EXPECT_GE(s, last - 1e-15) << "t " << 3.0 * i / 3000.0;
    EXPECT_GE(s_dot, -1e-12);
    last = s;
  }
  c.progress(path.start_time, s, s_dot);
  EXPECT_EQ(s_dot, 0.0);
  c.progress(path.start_time + path.duration - 1e-12, s, s_dot);
  EXPECT_LT(std::abs(s_dot), 1e-9);
  for (double t : {0.3, 0.75, 0.85, 1.5, 2.75, 3.1}) expect_twist_is_the_derivative(c, t);
}

TEST(CartesianInterpolation, BadArgumentsNameTheArgument) {
  auto expect_error = [](const CartesianPath& p, const std::string& fragment) {
    try {
      CartesianInterpolationController c(p);
      FAIL() << "expected InputError with " << fragment;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  CartesianPath p;
  p.waypoints = Eigen::MatrixXd::Zero(1, 6);
  expect_error(p, "argument \"waypoints\" is 1 x 6, expected k x 6 with k >= 2");
  p.waypoints = Eigen::MatrixXd::Zero(2, 6);
  p.duration = 0;
  expect_error(p, "argument \"duration\" must be a positive time");
  p.duration = 1;
  p.profile = "trapezoid";
  expect_error(p, "argument \"profile\" must be one of linear, cosine, minimum_jerk");
  p.profile = "knots";
  p.knot_times = (Eigen::VectorXd(3) << 0, 0.7, 0.6).finished();
  expect_error(p, "argument \"knot_times\" must be 2 or more increasing times in s from 0 to duration");
  p.knot_times = (Eigen::VectorXd(3) << 0, 0.5, 0.9).finished();  // ends before the duration (1 s)
  expect_error(p, "argument \"knot_times\" must be 2 or more increasing times");
  p.profile = "cosine";
  p.knot_times = (Eigen::VectorXd(2) << 0, 1).finished();
  expect_error(p, "argument \"knot_times\" belongs to profile \"knots\" only");
  CartesianPath arc;
  arc.axis = Eigen::Vector3d::Zero();
  expect_error(arc, "argument \"axis\" must be a non-zero finite vector");
}

// ---- CartesianStiffnessController on the real plant ----------------------------------------------------------

// The wrench the controller's torques make the end effector feel, read off the plant's forward dynamics: the
// end-effector acceleration under tau minus that under the compensation alone (same state, so the J' qdot terms
// cancel), times the operational-space inertia Lambda = (J M^-1 J')^-1.
Vector6d wrench_seen(const models::Plant& plant, const Eigen::VectorXd& tau, const Eigen::VectorXd& tau_comp) {
  const Eigen::MatrixXd J = plant.ee_jacobian();
  const Eigen::MatrixXd M = plant.mass_matrix();
  const Eigen::Matrix<double, 6, 6> G = J * M.llt().solve(J.transpose());
  const Vector6d a = J * (plant.forward_dynamics(tau) - plant.forward_dynamics(tau_comp));
  return G.ldlt().solve(a);
}

// The compensation-only torques: the same controller type with zero gains.
Eigen::VectorXd compensation_torques(const ArmModel& model, const models::Plant& plant, const Vector6d& target) {
  CartesianStiffnessGains zero;
  zero.cartesian_stiffness.setZero();
  zero.cartesian_damping.setZero();
  zero.nullspace_damping = 0.0;
  const CartesianStiffnessController c(model, zero);
  auto ws = c.make_workspace();
  return c.compute(plant.measurements(), {{"target_pose", target}}, {}, ws.get()).outputs.at("tau");
}

CartesianStiffnessGains test_gains() {
  CartesianStiffnessGains g;
  g.cartesian_stiffness = v6(4, 7, 9, 250, 400, 600);
  g.cartesian_damping = v6(0.05, 0.08, 0.1, 20, 35, 50);
  g.singularity_damping = 0.0;
  return g;
}

// Relative tolerance on the wrench seen: exact but for the controller's singularity damping delta (1e-6) in its
// operational-space inertia (damped_inverse floors the eigenvalues of J M^-1 J' at delta times the largest, a
// relative error up to (delta cond)^2 ~ 1e-4 with the wrist's small inertia, cond ~ 1e4) when the null-space
// damping acts: the tests below set delta = 0 (an exact pseudo-inverse), leaving round-off.
constexpr double kSeenTol = 1e-7;

TEST(CartesianStiffnessBehaviour, StiffnessSeenAtTheEndEffectorIsTheArgument) {
  const ArmModel model = setup_arm_model("kinova_gen3");
  const CartesianStiffnessGains g = test_gains();
  const CartesianStiffnessController c(model, g);
  auto ws = c.make_workspace();
  models::Plant plant{models::PlantSpec{}};  // at home, at rest
  const Vector6d pose = plant.ee_pose();
  // Each axis on its own, then all together: small offsets of the target (rotation vector, translation).
  for (int axis = 0; axis <= 6; ++axis) {
    Vector6d e = axis < 6 ? Vector6d(Vector6d::Unit(axis) * (axis < 3 ? 0.02 : 0.01)) : v6(0.01, -0.02, 0.015, 0.005, -0.01, 0.008);
    Vector6d target = pose;
    target.tail<3>() += e.tail<3>();
    const Eigen::Matrix3d R = Eigen::AngleAxisd(e.head<3>().norm(), e.head<3>().normalized()).toRotationMatrix() *
                              rotation_from_rpy(pose[0], pose[1], pose[2]);
    if (e.head<3>().norm() > 0) target.head<3>() = models::rotation_to_rpy(R);
    const Eigen::VectorXd tau = c.compute(plant.measurements(), {{"target_pose", target}}, {}, ws.get()).outputs.at("tau");
    const Vector6d seen = wrench_seen(plant, tau, compensation_torques(model, plant, target));
    const Vector6d expected = g.cartesian_stiffness.cwiseProduct(e);
    EXPECT_LT((seen - expected).norm(), kSeenTol * expected.norm()) << "axis " << axis << "\nseen " << seen.transpose()
                                                                     << "\nexpected " << expected.transpose();
  }
}

TEST(CartesianStiffnessBehaviour, DampingSeenAtTheEndEffectorIsTheArgument) {
  const ArmModel model = setup_arm_model("kinova_gen3");
  const CartesianStiffnessGains g = test_gains();
  const CartesianStiffnessController c(model, g);
  auto ws = c.make_workspace();
  models::Plant plant{models::PlantSpec{}};
  const Vector6d pose = plant.ee_pose();
  const Eigen::MatrixXd J = plant.ee_jacobian();
  for (const Vector6d& v : {v6(0.3, 0, 0, 0, 0, 0), v6(0, 0, 0, 0, 0.1, 0), v6(0.2, -0.1, 0.3, 0.05, -0.08, 0.1)}) {
    // A joint velocity giving the end effector the twist v (least norm: it also has a null-space part, which the
    // controller damps without touching the end effector).
    const Eigen::VectorXd qdot = J.transpose() * (J * J.transpose()).ldlt().solve(v);
    plant.set_qdot(qdot);
    ASSERT_LT((plant.ee_twist() - v).norm(), 1e-9);
    const Eigen::VectorXd tau = c.compute(plant.measurements(), {{"target_pose", pose}}, {}, ws.get()).outputs.at("tau");
    const Vector6d seen = wrench_seen(plant, tau, compensation_torques(model, plant, pose));
    const Vector6d expected = -g.cartesian_damping.cwiseProduct(v);
    EXPECT_LT((seen - expected).norm(), kSeenTol * expected.norm()) << "seen " << seen.transpose() << "\nexpected "
                                                                     << expected.transpose();
  }
}

TEST(CartesianStiffnessBehaviour, WeldedEndEffectorFeelsTheSpring) {
  // The static wrench on a welded end effector (the weld's reaction) after the null space has settled.
  models::PlantSpec spec;
  spec.options.weld_end_effector = true;
  models::Plant plant(spec);
  const CartesianStiffnessGains g = test_gains();
  const CartesianStiffnessController c(setup_arm_model("kinova_gen3"), g);
  auto ws = c.make_workspace();
  Vector6d target = plant.ee_pose();
  target.tail<3>() += Eigen::Vector3d(0.01, -0.02, 0.015);
  ControllerOutput out;
  for (int k = 0; k < 300; ++k) {
    out = c.compute(plant.measurements(), {{"target_pose", target}}, {}, ws.get());
    plant.advance(out.outputs.at("tau"), (k + 1) * 1e-3);
  }
  const Vector6d expected = v6(0, 0, 0, 250 * 0.01, -400 * 0.02, 600 * 0.015);
  EXPECT_LT((plant.weld_reaction() - expected).norm(), 0.01 * expected.norm())  // 1 %: the weld's compliance
      << plant.weld_reaction().transpose();
}

TEST(CartesianStiffnessBehaviour, NullspacePostureDoesNotMoveTheEndEffector) {
  const ArmModel model = setup_arm_model("kinova_gen3");
  CartesianStiffnessGains g = test_gains();
  g.nullspace_stiffness = 50.0;
  const CartesianStiffnessController c(model, g);
  auto ws = c.make_workspace();
  models::Plant plant{models::PlantSpec{}};
  const Vector6d pose = plant.ee_pose();
  Eigen::VectorXd posture = plant.q();
  posture[2] += 0.3;  // pull the elbow round
  const Eigen::VectorXd tau = c.compute(plant.measurements(), {{"target_pose", pose}, {"nullspace_posture", posture}}, {}, ws.get())
                                  .outputs.at("tau");
  const Eigen::VectorXd comp = compensation_torques(model, plant, pose);
  EXPECT_GT((tau - comp).norm(), 0.01);  // the posture spring acts ...
  EXPECT_LT(wrench_seen(plant, tau, comp).norm(), 1e-9);  // ... in the null space only (round-off)
  // And it accelerates the joints towards the posture: qddot = k N e with N the null-space projector, and
  // e' M N e >= 0 (M N is symmetric positive semidefinite).
  const Eigen::VectorXd qddot = plant.forward_dynamics(tau) - plant.forward_dynamics(comp);
  EXPECT_GT(qddot.dot(plant.mass_matrix() * (posture - plant.q())), 0.0);
}

}  // namespace
}  // namespace mcv::controllers
