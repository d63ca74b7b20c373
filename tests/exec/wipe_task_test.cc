// The wipe task (issue 11): tasks/wipe.yaml loads into a board scene with the eraser's tip on the strip's start,
// bad board input names the field and line, and the wipe success kind judges constructed runs (the tip placed by
// inverse kinematics at chosen depths along chosen paths, so the normal force is k * depth, known by hand).

#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <iostream>

#include "controllers/arm_controllers.h"
#include "core/error.h"
#include "core/io.h"
#include "exec/plant_closed_loop.h"
#include "exec/success.h"
#include "exec/task_spec.h"
#include "models/ik.h"
#include "models/urdf_loader.h"
#include "verify/linearize.h"
#include "verify/semistability.h"

namespace mcv::exec {
namespace {

TEST(WipeTask, FileLoadsIntoABoardSceneWithTheTipOnTheStrip) {
  const TaskSpec t = load_task_spec("tasks/wipe.yaml");
  EXPECT_EQ(t.name, "wipe");
  const models::WipeSpec* w = t.scene.find<models::WipeSpec>();
  ASSERT_NE(w, nullptr);
  EXPECT_DOUBLE_EQ(w->board_length, 0.5);
  EXPECT_DOUBLE_EQ(w->board_width, 0.8);
  EXPECT_DOUBLE_EQ(w->contact.stiffness, 1e4);
  EXPECT_DOUBLE_EQ(w->contact.friction, 0.5);
  EXPECT_EQ(w->mark_cells().size(), 80u);
  EXPECT_EQ(t.success_kind, "wipe");
  EXPECT_DOUBLE_EQ(t.wipe.desired_force, 5.0);
  EXPECT_DOUBLE_EQ(t.wipe.max_force, 30.0);
  EXPECT_DOUBLE_EQ(t.wipe.min_duration, 6.0);
  const SuccessKind* kind = find_success_kind("wipe");
  ASSERT_NE(kind, nullptr);
  EXPECT_NE(std::find(kind->obligations.begin(), kind->obligations.end(), "actuator_limits"), kind->obligations.end());
  models::Plant plant(t.plant_spec());
  t.apply_initial_state(plant);
  EXPECT_NEAR((plant.body_pose("Eraser").tail<3>() - Eigen::Vector3d(0.5, -0.2, 0.1)).norm(), 0.0, 1e-8);
  EXPECT_NEAR((plant.ee_pose().tail<3>() - Eigen::Vector3d(0.5, -0.2, 0.24)).norm(), 0.0, 1e-8);
}

void expect_error(const std::string& body, const std::string& fragment) {
  const auto dir = std::filesystem::temp_directory_path() / "mcv_wipe_task_test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "task.yaml").string();
  write_file_atomic(path, "name: t\ndescription: d\nrobot: kinova_gen3\nsuccess: {kind: wipe}\n" + body);
  try {
    load_task_spec(path);
    FAIL() << "expected InputError containing " << fragment;
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(path, 0), 0u) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
  }
}

TEST(WipeTask, BadInputNamesTheFieldAndLine) {
  expect_error("scene:\n  wipe:\n    contact_stiffness: -1\n",
               "field \"scene.wipe.contact_stiffness\" (line 7): expected a positive number (N/m), found \"-1\"");
  expect_error("scene:\n  wipe:\n    friction: 9\n",
               "field \"scene.wipe.friction\" (line 7): expected a number in [0, 5], found \"9\"");
  expect_error("scene:\n  wipe:\n    marks_y_end: 0.6\n",
               "field \"scene.wipe.marks_y_end\" (line 7): expected the strip of marks on the board [0.25, 0.75] x "
               "[-0.4, 0.4] m");
  // A board over the robot's base intersects the arm's start.
  expect_error("scene:\n  wipe:\n    board_x: 0.2\n    marks_x: 0.2\n",
               "field \"scene.wipe.board_x\" (line 7): expected the board clear of the arm's base");
  expect_error("scene:\n  wipe:\n    stiffness: 1000\n",
               "field \"scene.wipe.stiffness\" (line 7): unknown key (known: board_x,");
}

TEST(WipeTask, SuccessKeysAreStrict) {
  const auto dir = std::filesystem::temp_directory_path() / "mcv_wipe_task_test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "kind.yaml").string();
  write_file_atomic(path, "name: t\ndescription: d\nrobot: kinova_gen3\nsuccess: {kind: wipe, desired_forse: 3}\n");
  try {
    load_task_spec(path);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("field \"success.desired_forse\" (line 4): unknown key; did you mean "
                                         "\"desired_force\"?"),
              std::string::npos)
        << e.what();
  }
  write_file_atomic(path, "name: t\ndescription: d\nrobot: kinova_gen3\nsuccess: {kind: wipe, desired_force: 0}\n");
  EXPECT_THROW(load_task_spec(path), InputError);
}

// ---- the criterion on constructed runs ---------------------------------------------------------------------------

// A run whose tick k puts the tip at (marks_x, y(k), board_height - depth(k)) at rest (inverse kinematics from the
// previous tick's configuration), so its normal force is stiffness * depth exactly (qdot = 0: no damping, no
// friction). `ticks` samples 0.01 s apart.
Trajectory constructed_run(const TaskSpec& task, int ticks, const std::function<double(int)>& y,
                           const std::function<double(int)>& depth) {
  const models::WipeSpec& w = *task.scene.find<models::WipeSpec>();
  const models::Plant plant(task.plant_spec());
  const models::RobotDescription robot = models::load_urdf(models::urdf_path(task.robot));
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  tool.translation() = Eigen::Vector3d(0.0, 0.0, w.eraser_offset);
  Trajectory tr;
  for (const models::JointInfo& j : plant.joints()) tr.joint_names.push_back(j.name);
  tr.n_arm = plant.n_arm();
  tr.control_period = 0.01;
  Eigen::VectorXd q = plant.start_arm_configuration();
  for (int k = 0; k < ticks; ++k) {
    Eigen::Isometry3d target = w.start_pose();
    target.translation() = Eigen::Vector3d(w.marks_x, y(k), w.board_height - depth(k));
    const models::IkResult ik = models::solve_ik(robot, plant.ee_frame_name(), tool, target, q);
    EXPECT_TRUE(ik.converged) << "tick " << k;
    q = ik.q;
    TrajectorySample s;
    s.time = 0.01 * k;
    s.q = q;
    s.qdot = Eigen::VectorXd::Zero(q.size());
    s.tau = Eigen::VectorXd::Zero(tr.n_arm);
    s.saturated.assign(static_cast<std::size_t>(tr.n_arm), false);
    tr.samples.push_back(s);
  }
  return tr;
}

const CriterionCheck& named(const SuccessReport& r, const std::string& name) {
  for (const CriterionCheck& c : r.checks)
    if (c.name == name) return c;
  throw std::runtime_error("no check " + name);
}

constexpr int kTicks = 201;  // 2 mm per tick over the 0.4 m strip
double along_strip(int k) { return -0.2 + 0.4 * k / (kTicks - 1); }
// Depth (m) giving `force` newtons on the task's contact.
double depth_for(double force) { return force / 1e4; }

class WipeCriterionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    task = load_task_spec("tasks/wipe.yaml");
    criterion = task.wipe;
    criterion.min_duration = 0.0;
  }
  SuccessReport evaluate(const Trajectory& tr) const { return evaluate_wipe(tr, criterion, task.plant_spec()); }
  TaskSpec task;
  WipeCriterion criterion;
};

// The IK places the tip to ~1e-9 m: the force is k d to ~1e-5 N.
constexpr double kForceTolerance = 1e-4;  // N

TEST_F(WipeCriterionTest, PressingAtTheDesiredForceAlongTheStripSucceeds) {
  const Trajectory tr = constructed_run(task, kTicks, along_strip, [](int) { return depth_for(5.0); });
  const WipeMeasures m = measure_wipe(tr, criterion, task.plant_spec());
  EXPECT_EQ(m.first_contact, 0);
  EXPECT_NEAR(m.peak_force, 5.0, kForceTolerance);
  EXPECT_NEAR(m.path_length, 0.4, 1e-6);
  EXPECT_DOUBLE_EQ(m.erased_fraction, 1.0);
  EXPECT_DOUBLE_EQ(m.band_fraction, 1.0);
  const SuccessReport r = evaluate(tr);
  EXPECT_EQ(r.status, SuccessStatus::kSucceeded) << r.summary();
}

TEST_F(WipeCriterionTest, HalfTheStripErasesHalfTheCells) {
  // The tip stops at y = 0 (2 mm steps, then holding): cells up to y = 0.025 (the eraser's radius) are erased.
  const Trajectory tr = constructed_run(
      task, kTicks, [](int k) { return std::min(0.0, along_strip(k)); }, [](int) { return depth_for(5.0); });
  const SuccessReport r = evaluate(tr);
  EXPECT_EQ(r.status, SuccessStatus::kFailed);
  const CriterionCheck& erased = named(r, "erased_fraction");
  EXPECT_FALSE(erased.passed);
  // Rows with centres y <= 0.025 - sqrt(0.025^2 - 0.005^2) ~ 0.0005 .. the disc reaches x +-0.005 at y + 0.0245:
  // rows -0.195 .. 0.015 (22 of 40 rows) fall within 2.45 cm of y = 0.
  EXPECT_NEAR(erased.value, 22.0 / 40.0, 1e-12) << r.summary();
  EXPECT_TRUE(named(r, "force_band").passed);
  EXPECT_TRUE(named(r, "peak_force").passed);
}

TEST_F(WipeCriterionTest, ALightTouchErasesNothing) {
  // 0.5 N: below the 1 N erasing threshold and the 2.5 N band.
  const Trajectory tr = constructed_run(task, kTicks, along_strip, [](int) { return depth_for(0.5); });
  const SuccessReport r = evaluate(tr);
  EXPECT_EQ(r.status, SuccessStatus::kFailed);
  EXPECT_DOUBLE_EQ(named(r, "erased_fraction").value, 0.0);
  EXPECT_DOUBLE_EQ(named(r, "force_band").value, 0.0);
  EXPECT_TRUE(named(r, "peak_force").passed);
}

TEST_F(WipeCriterionTest, ThePeakAndTheBandAreJudgedOverThePath) {
  // 40 N on the first 5 % of the path (ticks 1..10), 5 N elsewhere: erased, in band over 95 % (> 90 %), but
  // the peak is over 30 N.
  auto spike = [](int lo, int hi) {
    return [lo, hi](int k) { return depth_for(k >= lo && k <= hi ? 40.0 : 5.0); };
  };
  SuccessReport r = evaluate(constructed_run(task, kTicks, along_strip, spike(1, 10)));
  EXPECT_TRUE(named(r, "erased_fraction").passed);
  EXPECT_NEAR(named(r, "force_band").value, 0.95, 1e-6);
  EXPECT_TRUE(named(r, "force_band").passed);
  EXPECT_NEAR(named(r, "peak_force").value, 40.0, kForceTolerance);
  EXPECT_FALSE(named(r, "peak_force").passed);
  // 12 N (above 2 F, below the peak bound) over 15 % of the path: the band fails alone.
  auto over = [](int k) { return depth_for(k >= 1 && k <= 30 ? 12.0 : 5.0); };
  r = evaluate(constructed_run(task, kTicks, along_strip, over));
  EXPECT_NEAR(named(r, "force_band").value, 0.85, 1e-6);
  EXPECT_FALSE(named(r, "force_band").passed);
  EXPECT_TRUE(named(r, "peak_force").passed);
  EXPECT_TRUE(named(r, "erased_fraction").passed);
  // Path before first contact does not count: hovering 1 mm above for the first half, then pressing.
  auto late = [](int k) { return k < 100 ? -0.001 : depth_for(5.0); };
  const WipeMeasures m = measure_wipe(constructed_run(task, kTicks, along_strip, late), criterion, task.plant_spec());
  EXPECT_EQ(m.first_contact, 100);
  EXPECT_NEAR(m.path_length, 0.2, 1e-6);
  EXPECT_DOUBLE_EQ(m.band_fraction, 1.0);
  EXPECT_LT(m.erased_fraction, 0.6);
}

TEST_F(WipeCriterionTest, NeedsAWipeScene) {
  TaskSpec other = load_task_spec("tasks/open_door.yaml");
  const Trajectory tr = constructed_run(task, 2, along_strip, [](int) { return 0.0; });
  EXPECT_THROW(evaluate_wipe(tr, criterion, other.plant_spec()), InputError);
  criterion.contact_sensor = "Grip";
  EXPECT_THROW(evaluate(tr), InputError);
}


// ---- the sampled-data trap of force loops against stiff contact (issue 11) --------------------------------------

// PoseForceController holding the start pose on five axes and pressing along world z with F = 5 N, the force
// corrected by the measured contact force with gain kf: w_z = -(F + kf (F - f_measured)). In continuous time the
// loop only scales the contact's stiffness and damping by (1 + kf): stable for every kf >= 0. Sampled at 1 kHz
// with zero-order hold, the measured force's damping part (c = 100 N s/m) comes back one period late, which
// pumps energy once kf c T exceeds about twice the arm's inertia along z.
ControlSystem force_loop(const TaskSpec& task, double kf) {
  const controllers::ArmModel model = controllers::setup_arm_model("kinova_gen3");
  models::Plant plant(task.plant_spec());
  task.apply_initial_state(plant);
  const models::Vector6d start = plant.ee_pose();
  Eigen::VectorXd mask = Eigen::VectorXd::Zero(6);
  mask[5] = 1.0;
  controllers::PoseForceGains gains;
  // The dynamically consistent null space: with velocity_weighted_redundancy = 1 the contact wrench (which the
  // controller's tau_0 does not see) drives the self-motion, a slow continuous-time instability (abscissa
  // 0.6 1/s at this equilibrium, measured).
  gains.velocity_weighted_redundancy = 0.0;
  return ControlSystem(nullptr, TaskConverter(),
                       std::make_unique<controllers::PoseForceController>(model, mask, gains),
                       [start, kf](const models::Measurements& y, const PortValues&) {
                         constexpr double F = 5.0;
                         PortValues p;
                         p["target_pose"] = start;
                         Eigen::VectorXd w = Eigen::VectorXd::Zero(6);
                         w[5] = -(F + kf * (F - y.ee_wrench[5]));
                         p["wrench"] = w;
                         return p;
                       });
}

struct LoopVerdict {
  double continuous_max_real = 0.0;  // max Re eig(A_c + B_c K_x)
  double spectral_radius = 0.0;      // of the one-period map Phi
  verify::ObligationStatus sampled = verify::ObligationStatus::kInconclusive;
  double contact_force = 0.0;        // at the equilibrium, N
  std::string message;
};

// The equilibrium of the open-loop force design (kf = 0), found on its sampled-data loop: where the contact
// force is F, so the correction vanishes and it is the equilibrium of every kf.
Eigen::VectorXd pressing_equilibrium(const TaskSpec& task) {
  auto system = std::make_shared<const ControlSystem>(force_loop(task, 0.0));
  PlantLoopOptions o;
  o.control_period = task.control_period();
  const std::unique_ptr<verify::ClosedLoop> loop = make_plant_closed_loop(system, task.plant_spec(), o);
  models::Plant plant(task.plant_spec());
  task.apply_initial_state(plant);
  const verify::EquilibriumResult eq =
      verify::find_equilibrium(*loop, plant_loop_state(plant), verify::EquilibriumOptions{1e-9, 50, 30});
  EXPECT_EQ(eq.status, verify::EquilibriumStatus::kConverged) << eq.message;
  return eq.x;
}

LoopVerdict analyse(const TaskSpec& task, double kf, const Eigen::VectorXd& x_eq) {
  auto system = std::make_shared<const ControlSystem>(force_loop(task, kf));
  PlantLoopOptions o;
  o.control_period = task.control_period();
  const std::unique_ptr<verify::ClosedLoop> loop = make_plant_closed_loop(system, task.plant_spec(), o);
  models::Plant plant(task.plant_spec());
  LoopVerdict v;
  plant.set_state(x_eq.head(plant.nq()), x_eq.tail(plant.nq()));
  v.contact_force = plant.wrench("Contact")[5];
  const verify::SampledDataLinearization lin = verify::linearize_sampled_data(*loop, x_eq);
  v.continuous_max_real = lin.A_cl.eigenvalues().real().maxCoeff();
  v.spectral_radius = lin.Phi.eigenvalues().cwiseAbs().maxCoeff();
  const verify::Obligation ob = verify::check_plant_semistability(*loop, x_eq);
  v.sampled = ob.status;
  v.message = ob.message;
  return v;
}

TEST(WipeForceLoop, ContinuousTimeCallsAStiffForceLoopStableThatTheSampledDataCheckRefutes) {
  const TaskSpec task = load_task_spec("tasks/wipe.yaml");
  // Open-loop force (the wiping design's way): the equilibrium presses with F, and the sampled loop is
  // semistable (the redundant arm's self-motion is the manifold of equilibria).
  const Eigen::VectorXd x_eq = pressing_equilibrium(task);
  const LoopVerdict open = analyse(task, 0.0, x_eq);
  EXPECT_NEAR(open.contact_force, 5.0, 0.01);
  EXPECT_EQ(open.sampled, verify::ObligationStatus::kCertified);
  // kf = 100: stable in continuous time (up to the zero eigenvalues of the self-motion), refuted at 1 kHz.
  // A moderate force loop is certified (measured: kf <= 40 holds, the spectral radius 1 of the self-motion).
  EXPECT_EQ(analyse(task, 20.0, x_eq).sampled, verify::ObligationStatus::kCertified);
  const double kf = 100.0;
  const LoopVerdict stiff = analyse(task, kf, x_eq);
  std::cout << "force gain " << kf << ": continuous max Re " << stiff.continuous_max_real
            << ", sampled spectral radius " << stiff.spectral_radius << "; " << stiff.message << "\n";
  EXPECT_NEAR(stiff.contact_force, 5.0, 0.01);
  EXPECT_LT(stiff.continuous_max_real, 1e-6);
  EXPECT_GT(stiff.spectral_radius, 1.0);
  EXPECT_EQ(stiff.sampled, verify::ObligationStatus::kRefuted);
}

}  // namespace
}  // namespace mcv::exec
