// The balance scene, hand-designed (issue 3): LQR on a linear cart-pole model + PoseForceController, run on the
// real Simbody plant for 10 s at 1 kHz with zero-order hold, judged by the task's own success criterion.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "core/error.h"
#include "core/io.h"
#include "exec/executor.h"
#include "exec/reference_designs.h"
#include "exec/success.h"
#include "exec/task_spec.h"

namespace mcv::exec {
namespace {

RunResult run_balance(const TaskSpec& task, const BalanceDesign& design) {
  models::Plant plant(task.plant_spec());
  task.apply_initial_state(plant);
  RunOptions options;
  options.control_period = task.control_period();
  options.duration = task.duration;
  return run(design.system, plant, options);
}

TEST(Balance, LqrOnCartPlusArmInertiaModelSucceeds) {
  const TaskSpec task = load_task_spec("tasks/balance.yaml");
  const BalanceDesign design = make_balance_design(task);
  // The cart the LQR designs for is the 0.1 kg cart plus the arm's operational-space inertia along y at home,
  // which dominates (the arm is heavier than the cart).
  EXPECT_GT(design.arm_inertia_y.held, 10 * task.scene.find<models::CartPoleSpec>()->cart_mass);
  EXPECT_GE(design.arm_inertia_y.held, design.arm_inertia_y.free);
  EXPECT_DOUBLE_EQ(design.effective_cart_mass, task.scene.find<models::CartPoleSpec>()->cart_mass + design.arm_inertia_y.held);

  const RunResult r = run_balance(task, design);
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  ASSERT_EQ(r.trajectory.samples.size(), 10000u);
  EXPECT_NEAR(r.trajectory.samples.front().q[r.trajectory.n_arm], 0.1, 1e-12);  // PolePin starts at 0.1 rad
  const SuccessReport report = evaluate_balance(r.trajectory, task.balance);
  EXPECT_EQ(report.status, SuccessStatus::kSucceeded) << report.summary();
  EXPECT_EQ(report.checks.size(), 7u);

  // The recorded trajectory goes to CSV and JSON (atomic writes) and reads back with every sample.
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "mcv_exec_balance_test";
  std::filesystem::create_directories(dir);
  r.trajectory.write_csv((dir / "balance.csv").string());
  r.trajectory.write_json((dir / "balance.json").string());
  const Json j = read_json_file((dir / "balance.json").string());
  EXPECT_EQ(j.at("time").size(), 10000u);
  EXPECT_EQ(j.at("joint_names").back(), "PolePin");
  EXPECT_EQ(j.at("task_state").at(0).size(), 4u);
  EXPECT_EQ(j.at("task_control").at(0).size(), 1u);
  const std::string csv = read_text_file((dir / "balance.csv").string());
  EXPECT_EQ(static_cast<std::size_t>(std::count(csv.begin(), csv.end(), '\n')), 10001u);  // header + samples
  EXPECT_EQ(csv.rfind("time,q_Actuator1", 0), 0u);
  std::filesystem::remove_all(dir);
}

// The model finding: a task model that counts only the cart's 0.1 kg under-estimates the inertia the force moves
// by a factor of ~18; its LQR gains are far too small, the pole falls and the arm runs away.
TEST(Balance, CartOnlyModelDiverges) {
  const TaskSpec task = load_task_spec("tasks/balance.yaml");
  BalanceDesignOptions options;
  options.cart_mass_model = CartMassModel::kCartOnly;
  const BalanceDesign design = make_balance_design(task, options);
  EXPECT_DOUBLE_EQ(design.effective_cart_mass, 0.1);
  const RunResult r = run_balance(task, design);
  EXPECT_EQ(r.status, RunStatus::kDiverged);
  EXPECT_LT(r.end_time, task.duration);
  const SuccessReport report = evaluate_balance(r.trajectory, task.balance);
  EXPECT_EQ(report.status, SuccessStatus::kFailed);
}

TEST(Balance, LinearModelSignConventions) {
  models::CartPoleSpec cp;
  const controllers::LinearModel m = balance_linear_model(2.0, cp);
  // A positive angle (tip towards -y) grows by itself (upright is unstable) ...
  EXPECT_GT(m.A(3, 1), 0.0);
  // ... and pushing the cart towards +y tilts the pole further towards -y (theta grows).
  EXPECT_GT(m.B(3, 0), 0.0);
  EXPECT_NEAR(m.A(3, 1), (2.0 + cp.pole_mass) * 9.81 / (2.0 * cp.pole_length), 1e-12);
  EXPECT_THROW(balance_linear_model(0.0, cp), InputError);
}

}  // namespace
}  // namespace mcv::exec
