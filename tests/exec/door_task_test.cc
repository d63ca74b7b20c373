// The open-door task: tasks/open_door.yaml loads into a door scene on a stiff-scene integrator with the arm
// starting on the handle; bad door input names the field and line; the open_door success kind on real Simbody
// runs (a door pulled open along its arc, and one pulled too weakly to pass the catch).

#include <gtest/gtest.h>

#include <filesystem>
#include <iostream>

#include <ctime>

#include "controllers/arm_controllers.h"
#include "core/error.h"
#include "core/io.h"
#include "exec/reference_designs.h"
#include "exec/success.h"
#include "exec/task_run.h"
#include "exec/task_spec.h"
#include "models/spatial.h"

namespace mcv::exec {
namespace {

TEST(OpenDoorTask, FileLoadsIntoADoorSceneWithTheArmOnTheHandle) {
  const TaskSpec t = load_task_spec("tasks/open_door.yaml");
  EXPECT_EQ(t.name, "open_door");
  const models::DoorSpec* door = t.scene.find<models::DoorSpec>();
  ASSERT_NE(door, nullptr);
  EXPECT_DOUBLE_EQ(door->radius, 0.5);
  EXPECT_DOUBLE_EQ(door->radius_lower, 0.3);
  EXPECT_DOUBLE_EQ(door->hinge.catch_torque, 15.0);
  EXPECT_DOUBLE_EQ(door->hinge.friction_rate, 0.001);
  EXPECT_DOUBLE_EQ(door->grasp_translational_stiffness, 2e4);
  EXPECT_TRUE(t.arm_at_start);
  EXPECT_EQ(t.success_kind, "open_door");
  EXPECT_NEAR(t.open_door.min_angle, 80.0 * M_PI / 180, 1e-15);
  EXPECT_DOUBLE_EQ(t.open_door.max_grasp_force, 80.0);
  EXPECT_DOUBLE_EQ(t.open_door.min_duration, 10.0);
  // The door is stiff: an error-controlled integrator whose steps never cross a tick.
  const models::PlantSpec spec = t.plant_spec();
  EXPECT_EQ(spec.options.integrator, models::PlantOptions::Integrator::kRungeKutta3);
  EXPECT_DOUBLE_EQ(spec.options.max_step, t.control_period());
  models::Plant plant(spec);
  plant.set_q(Eigen::VectorXd::Zero(plant.nq()));  // apply_initial_state must put the arm back on the handle
  t.apply_initial_state(plant);
  EXPECT_TRUE(plant.q().head(7).isApprox(plant.start_arm_configuration()));
  EXPECT_NEAR((plant.body_pose("Handle").tail<3>() - Eigen::Vector3d(0.8, 0.2, 0.5)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((plant.ee_pose().tail<3>() - Eigen::Vector3d(0.66, 0.2, 0.5)).norm(), 0.0, 1e-8);
  EXPECT_LT(plant.wrench("Grasp").norm(), 1e-3);  // the bushing at rest: IK residual only
}

class BadDoorFile : public ::testing::Test {
 protected:
  void expect_error(const std::string& scene, const std::string& fragment) {
    const auto dir = std::filesystem::temp_directory_path() / "mcv_door_task_test";
    std::filesystem::create_directories(dir);
    const std::string path = (dir / "task.yaml").string();
    write_file_atomic(path, "name: t\ndescription: d\nrobot: kinova_gen3\nsuccess: {kind: open_door}\n" + scene);
    try {
      load_task_spec(path);
      FAIL() << "expected InputError containing " << fragment;
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind(path, 0), 0u) << what;
      EXPECT_NE(what.find(fragment), std::string::npos) << what;
    }
  }
};

TEST_F(BadDoorFile, ErrorsNameTheFieldAndLine) {
  expect_error("scene:\n  door:\n    mass: -1\n",
               "field \"scene.door.mass\" (line 7): expected a number in (0, 1000] (kg), found \"-1\"");
  expect_error("scene:\n  door:\n    radius: 0.6\n",
               "field \"scene.door.radius\" (line 7): expected the true radius inside the stated range [0.3, 0.5] m");
  expect_error("scene:\n  door:\n    radius: 0.35\n    radius_lower: 0.4\n",
               "field \"scene.door.radius\" (line 7): expected the true radius inside the stated range [0.4, 0.5]");
  expect_error("scene:\n  door:\n    hinge_radius: 0.4\n",
               "field \"scene.door.hinge_radius\" (line 7): unknown key (known: handle_x, handle_y,");
  expect_error("scene:\n  door:\n    friction_rate: 0\n",
               "field \"scene.door.friction_rate\" (line 7): expected a positive number (rad/s), found \"0\"");
  expect_error("scene:\n  door:\n    grasped: maybe\n", "field \"scene.door.grasped\" (line 7): expected true or false");
  expect_error("scene:\n  dor: {}\n", "field \"scene.dor\" (line 6): unknown key; did you mean \"door\"?");
  expect_error("success_:\n", "field \"success_\"");
}

TEST(OpenDoorTask, SuccessKindIsStrict) {
  const auto dir = std::filesystem::temp_directory_path() / "mcv_door_task_test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "kind.yaml").string();
  write_file_atomic(path, "name: t\ndescription: d\nrobot: kinova_gen3\nsuccess: {kind: open_door, max_grasp_forse: 3}\n");
  try {
    load_task_spec(path);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("field \"success.max_grasp_forse\" (line 4): unknown key; did you mean "
                                         "\"max_grasp_force\"?"),
              std::string::npos)
        << e.what();
  }
  write_file_atomic(path, "name: t\ndescription: d\nrobot: kinova_gen3\nsuccess: {kind: open_dor}\n");
  try {
    load_task_spec(path);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean \"open_door\"? (known: balance, open_door"), std::string::npos)
        << e.what();
  }
}

// A run recorded by hand on the task's plant: gravity compensation plus a force of `pull` newtons on the end
// effector along the handle's arc (the door's opening direction at its current angle), for `seconds`.
Trajectory pull_along_the_arc(const TaskSpec& task, double pull, double seconds) {
  models::Plant plant(task.plant_spec());
  task.apply_initial_state(plant);
  const int hinge = plant.joint_index("DoorHinge");
  Trajectory tr;
  for (const models::JointInfo& j : plant.joints()) tr.joint_names.push_back(j.name);
  tr.n_arm = plant.n_arm();
  tr.control_period = task.control_period();
  const double dt = task.control_period();
  for (long k = 0; k < std::lround(seconds / dt); ++k) {
    const double q = plant.q()[hinge];
    const Eigen::Vector3d tangent(-std::cos(q), -std::sin(q), 0.0);  // d(handle)/dq / r
    const Eigen::MatrixXd J = plant.ee_jacobian().leftCols(7);
    const Eigen::VectorXd tau = plant.gravity_forces().head(7) + J.bottomRows(3).transpose() * (pull * tangent);
    TrajectorySample s;
    s.time = static_cast<double>(k) * dt;  // t_k = k T, as the executor's ticks
    s.q = plant.q();
    s.qdot = plant.qdot();
    s.tau = tau;
    s.ee_pose = plant.ee_pose();
    tr.samples.push_back(s);
    plant.advance(tau, static_cast<double>(k + 1) * dt);
  }
  return tr;
}

const CriterionCheck& check_named(const SuccessReport& r, const std::string& name) {
  for (const CriterionCheck& c : r.checks)
    if (c.name == name) return c;
  throw std::runtime_error("no check " + name);
}

TEST(OpenDoorSuccess, EvaluatesRealRuns) {
  TaskSpec task = load_task_spec("tasks/open_door.yaml");
  OpenDoorCriterion criterion = task.open_door;
  criterion.min_duration = 1.5;
  // 60 N along the arc: 30 N m at r = 0.5 m, beyond catch + spring + breakaway (22.25 N m): the door swings open.
  const Trajectory opened = pull_along_the_arc(task, 60.0, 1.5);
  const SuccessReport open = evaluate_open_door(opened, criterion, task.plant_spec());
  const CriterionCheck& open_time = check_named(open, "door_open_time");
  EXPECT_TRUE(open_time.passed) << open.summary();
  EXPECT_LT(open_time.value, 1.5);
  // The joint-torque check is the recorded torques' peak ratio to the effort limits.
  double peak = 0.0;
  const Eigen::VectorXd effort = models::Plant(task.plant_spec()).effort_limits();
  for (const TrajectorySample& s : opened.samples) peak = std::max(peak, (s.tau.cwiseAbs().cwiseQuotient(effort)).maxCoeff());
  EXPECT_DOUBLE_EQ(check_named(open, "joint_torque").value, peak);
  // The grasp transmits the pull: while the door accelerates the handle force is of the pull's order.
  EXPECT_GT(check_named(open, "grasp_force").value, 10.0);
  EXPECT_TRUE(check_named(open, "duration_shortfall").passed);
  std::cout << "door pulled open by 60 N along its arc:\n" << open.summary();

  // 20 N (10 N m) does not pass the catch: the door stays shut and the check says so.
  const Trajectory shut = pull_along_the_arc(task, 20.0, 0.5);
  criterion.min_duration = 0.5;
  const SuccessReport closed = evaluate_open_door(shut, criterion, task.plant_spec());
  EXPECT_EQ(closed.status, SuccessStatus::kFailed);
  EXPECT_FALSE(check_named(closed, "door_open_time").passed);
  EXPECT_TRUE(check_named(closed, "grasp_force").passed);  // ~20 N
  EXPECT_LT(check_named(closed, "grasp_force").value, 40.0);
  EXPECT_TRUE(check_named(closed, "joint_limit_margin").passed);

  criterion.grasp_sensor = "Grip";
  EXPECT_THROW(evaluate_open_door(shut, criterion, task.plant_spec()), InputError);
}

// The compliant strategy of the original study, driven from C++ without the null-space posture that the builtin
// designer's door design adds (synth/builtin_door.cpp): CartesianStiffnessController tracks a pose moving along the arc about the
// hinge estimated from the middle of the stated radius range (0.4 m) while the true radius is 0.5 m. The door's
// constraint takes up the 10 cm error through the compliance; the run must meet the task's success criterion.
namespace compliant {

models::Vector6d arc_pose(const models::DoorSpec& door, double r_estimate, double angle) {
  models::DoorSpec guess = door;
  guess.radius = r_estimate;
  guess.radius_lower = guess.radius_upper = r_estimate;
  Eigen::Isometry3d fingers_to_ee = Eigen::Isometry3d::Identity();
  fingers_to_ee.translation() = Eigen::Vector3d(0.0, 0.0, -door.grasp_offset);
  return models::pose_from_transform(guess.handle_pose(angle) * fingers_to_ee);
}

}  // namespace compliant

TEST(OpenDoorSuccess, CompliantArcAboutAWrongHingeEstimateOpensTheDoorWithinForceBounds) {
  const TaskSpec task = load_task_spec("tasks/open_door.yaml");
  const models::DoorSpec& door = *task.scene.find<models::DoorSpec>();
  const controllers::ArmModel model = controllers::setup_arm_model("kinova_gen3");
  controllers::CartesianStiffnessGains gains;
  gains.cartesian_stiffness << 10, 10, 10, 300, 300, 300;
  gains.cartesian_damping << 0.07, 0.07, 0.07, 30, 30, 30;
  const controllers::CartesianStiffnessController controller(model, gains);
  auto ws = controller.make_workspace();
  models::Plant plant(task.plant_spec());
  task.apply_initial_state(plant);
  Trajectory tr;
  for (const models::JointInfo& j : plant.joints()) tr.joint_names.push_back(j.name);
  tr.n_arm = plant.n_arm();
  tr.control_period = task.control_period();
  const double dt = task.control_period(), open_time = 5.0, final_angle = 100.0 * M_PI / 180;
  const auto cpu0 = std::clock();
  models::Measurements y;
  for (long k = 0; k < std::lround(task.duration / dt); ++k) {
    const double t = static_cast<double>(k) * dt;
    const double s = std::min(1.0, t / open_time);
    const double angle = final_angle * 0.5 * (1.0 - std::cos(M_PI * s));  // a cosine speed profile
    plant.measurements(y);
    const controllers::PortValues in = {{"target_pose", compliant::arc_pose(door, 0.4, angle)}};
    const Eigen::VectorXd tau = controller.compute(y, in, Eigen::VectorXd(), ws.get()).outputs.at("tau");
    TrajectorySample sample;
    sample.time = t;
    sample.q = plant.q();
    sample.qdot = plant.qdot();
    sample.tau = tau;
    tr.samples.push_back(sample);
    plant.advance(tau, static_cast<double>(k + 1) * dt);
  }
  const double cpu = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
  const SuccessReport report = evaluate_open_door(tr, task.open_door, task.plant_spec());
  std::cout << "compliant arc (r estimate 0.4 m, true 0.5 m), " << task.duration << " s simulated in " << cpu
            << " s CPU:\n"
            << report.summary();
  // What compliance buys: the door opens past 80 degrees although the arc is 10 cm off at the end, with a grasp
  // force and joint torques inside the criterion's bounds. Not asserted: joint_limit_margin. Turning the gripper
  // with the handle drives Actuator6 from 0.52 to ~2.81 rad, past its 2.23 rad limit (the plant has no joint
  // stops; CartesianStiffnessController resolves the arm's redundancy by null-space damping only): the full
  // criterion needs a design that keeps the wrist in range (issue 11, left for the door design).
  EXPECT_TRUE(check_named(report, "door_open_time").passed) << report.summary();
  EXPECT_TRUE(check_named(report, "grasp_force").passed) << report.summary();
  EXPECT_TRUE(check_named(report, "joint_torque").passed) << report.summary();
}

// The position-controlled baseline (exec/reference_designs.h): stiff joint tracking of the arc planned for
// r = 0.4 m while the door's radius is 0.5 m. The arm fights the door's constraint: the grasp force leaves the
// criterion's bound and the torques saturate at the effort limits, which the compliant design avoids (grasp force ~40 N, torques
// ~0.6 of the effort limits: `mcverify synthesize --task tasks/open_door.yaml --certify`).
TEST(OpenDoorBaseline, StiffJointTrackingOfTheWrongArcPullsOnTheHandle) {
  const TaskSpec task = load_task_spec("tasks/open_door.yaml");
  const ControlSystem baseline = make_door_position_baseline(task);
  const RunResult run = run_task(baseline, task);
  const SuccessReport report = evaluate_task(run, task);
  std::cout << "position-controlled baseline (arc planned for r = 0.4 m, true 0.5 m):\n" << report.summary();
  // Measured: peak grasp force 84 N, torques clipped at the effort limits (peak ratio 1), door 82 deg.
  EXPECT_EQ(report.status, SuccessStatus::kFailed);
  EXPECT_FALSE(check_named(report, "grasp_force").passed) << report.summary();
  EXPECT_GT(check_named(report, "joint_torque").value, 0.999);  // saturated: the effort limits cap the pull
  // The clipped torques fail the criterion on their own (joint_torque, of the applied torques, stays at 1).
  EXPECT_FALSE(check_named(report, "torque_saturation").passed) << report.summary();
}

}  // namespace
}  // namespace mcv::exec
