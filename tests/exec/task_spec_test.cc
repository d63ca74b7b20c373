// Task specifications: tasks/balance.yaml loads with the numbers; bad files fail naming file and field.

#include <gtest/gtest.h>

#include <filesystem>

#include "core/error.h"
#include "core/io.h"
#include "exec/task_spec.h"

namespace mcv::exec {
namespace {

TEST(TaskSpec, BalanceFile) {
  const TaskSpec t = load_task_spec("tasks/balance.yaml");
  EXPECT_EQ(t.name, "balance");
  EXPECT_FALSE(t.description.empty());
  EXPECT_EQ(t.robot, models::ArmType::kKinovaGen3);
  ASSERT_TRUE(t.scene.has_cart_pole);
  EXPECT_DOUBLE_EQ(t.scene.cart_pole.cart_mass, 0.1);
  EXPECT_DOUBLE_EQ(t.scene.cart_pole.pole_mass, 0.01);
  EXPECT_DOUBLE_EQ(t.scene.cart_pole.pole_length, 0.25);
  EXPECT_TRUE(t.arm_at_home);
  EXPECT_DOUBLE_EQ(t.initial_joints.at("PolePin"), 0.1);
  EXPECT_DOUBLE_EQ(t.control_rate, 1000.0);
  EXPECT_DOUBLE_EQ(t.duration, 10.0);
  EXPECT_EQ(t.success_kind, "balance");
  EXPECT_DOUBLE_EQ(t.balance.angle_tolerance, 0.02);
  EXPECT_DOUBLE_EQ(t.balance.settle_time, 3.0);
  EXPECT_DOUBLE_EQ(t.balance.ee_y_max_deviation, 0.08);
  EXPECT_DOUBLE_EQ(t.balance.min_duration, 10.0);
  EXPECT_EQ(t.generalisation.size(), 3u);
  EXPECT_EQ(t.generalisation_trials, 10);
  EXPECT_EQ(t.obligations.at("task_convergence").samples, 30);
  EXPECT_EQ(t.obligations.at("task_success").samples, 20);
  EXPECT_DOUBLE_EQ(t.initial_set.arm_position, 0.0002);
  EXPECT_DOUBLE_EQ(t.initial_set.joint_velocities.at("PolePin").second, 0.05);
  EXPECT_DOUBLE_EQ(t.obligations.at("riccati").horizon, 10.0);  // defaults to the duration

  // The executor's integrator: explicit Heun at one step per control period.
  const models::PlantSpec spec = t.plant_spec();
  EXPECT_EQ(spec.options.integrator, models::PlantOptions::Integrator::kExplicitHeun);
  EXPECT_DOUBLE_EQ(spec.options.fixed_step, t.control_period());
  models::Plant plant(spec);
  t.apply_initial_state(plant);
  EXPECT_DOUBLE_EQ(plant.q()[plant.joint_index("PolePin")], 0.1);
}

class BadTaskFile : public ::testing::Test {
 protected:
  std::string write(const std::string& text) {
    const auto dir = std::filesystem::temp_directory_path() / "mcv_task_spec_test";
    std::filesystem::create_directories(dir);
    const std::string path = (dir / "task.yaml").string();
    write_file_atomic(path, text);
    return path;
  }
  void expect_error(const std::string& text, const std::string& fragment) {
    const std::string path = write(text);
    try {
      load_task_spec(path);
      FAIL() << "expected InputError containing " << fragment;
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind(path, 0), 0u) << what;  // names the file first
      EXPECT_NE(what.find(fragment), std::string::npos) << what;
    }
  }
};

constexpr const char* kMinimal = "name: t\ndescription: d\nrobot: kinova_gen3\nsuccess: {kind: balance}\n";

TEST_F(BadTaskFile, MinimalFileTakesDefaults) {
  const TaskSpec t = load_task_spec(write(kMinimal));
  EXPECT_FALSE(t.scene.has_cart_pole);
  EXPECT_DOUBLE_EQ(t.control_rate, 1000.0);
}

TEST_F(BadTaskFile, ErrorsNameFileAndField) {
  expect_error("description: d\nrobot: kinova_gen3\nsuccess: {kind: balance}\n", "field \"name\"");
  expect_error("name: t\ndescription: d\nrobot: ur5\nsuccess: {kind: balance}\n", "field \"robot\"");
  expect_error(std::string(kMinimal) + "scene:\n  cart_pole:\n    cart_mass: abc\n",
               "field \"scene.cart_pole.cart_mass\" (line 7): expected a finite number, found \"abc\"");
  expect_error(std::string(kMinimal) + "scene: {cart_pole: {pole_length: -1}}\n",
               "field \"scene.cart_pole.pole_length\"");
  expect_error(std::string(kMinimal) + "control_rate: 0\n", "field \"control_rate\"");
  expect_error("name: t\ndescription: d\nrobot: kinova_gen3\nsuccess: {kind: juggle}\n", "unknown kind \"juggle\"");
  expect_error(std::string(kMinimal) + "generalisation: {ranges: {pole_mass: [0.5, 0.1]}}\n",
               "field \"generalisation.ranges.pole_mass\"");
  expect_error(std::string(kMinimal) + "obligations: {riccati: {confidence: 1.5}}\n",
               "field \"obligations.riccati.confidence\"");
  expect_error("name: [unclosed\n", "line");
}

TEST_F(BadTaskFile, ObligationsAndInitialSetAreStrict) {
  expect_error(std::string(kMinimal) + "obligations: {region_of_atraction: {samples: 5}}\n",
               "field \"obligations.region_of_atraction\" (line 5): unknown obligation (registered: interface,");
  expect_error(std::string(kMinimal) + "obligations: {task_success: {samples: 5, confidnce: 0.9}}\n",
               "field \"obligations.task_success.confidnce\"");
  expect_error(std::string(kMinimal) + "obligations: {task_success: {horizon: 3}}\n",
               "field \"obligations.task_success.horizon\"");  // task_success runs the task's duration
  expect_error(std::string(kMinimal) + "obligations: {riccati: {tolerance: 3}}\n",
               "field \"obligations.riccati.tolerance\"");      // riccati has no tolerance setting
  expect_error(std::string(kMinimal) + "obligations: {task_success: {samples: 3000000000}}\n",
               "expected a positive integer of at most 1000000");
  expect_error(std::string(kMinimal) + "initial_set: {arm_positon: 0.1}\n", "field \"initial_set.arm_positon\"");
  expect_error(std::string(kMinimal) + "initial_set: {joints: {PolePin: [0.2, -0.2]}}\n",
               "field \"initial_set.joints.PolePin\"");
}

TEST_F(BadTaskFile, InitialSetCoversTheFullState) {
  const TaskSpec t = load_task_spec(write(std::string(kMinimal) + "scene: {cart_pole: {}}\n" +
                                          "initial_state: {joints: {PolePin: 0.1}}\n" +
                                          "initial_set: {arm_position: 0.01, joint_velocities: {PolePin: [-1, 2]}}\n"));
  models::Plant plant(t.plant_spec());
  Eigen::VectorXd lo, hi;
  t.initial_box(plant, lo, hi);
  const int nq = plant.nq(), pole = plant.joint_index("PolePin");
  ASSERT_EQ(lo.size(), 2 * nq);
  const Eigen::VectorXd home = models::home_configuration(t.robot);
  for (int j = 0; j < plant.n_arm(); ++j) {
    EXPECT_NEAR(hi[j] - home[j], 0.01, 1e-14);  // one rounding of home[j] +- 0.01
    EXPECT_NEAR(home[j] - lo[j], 0.01, 1e-14);
    EXPECT_DOUBLE_EQ(hi[nq + j], 0.001);  // the arm_velocity default
  }
  EXPECT_DOUBLE_EQ(lo[pole], -0.1);  // default: [-|q0|, |q0|]
  EXPECT_DOUBLE_EQ(hi[pole], 0.1);
  EXPECT_DOUBLE_EQ(lo[nq + pole], -1.0);
  EXPECT_DOUBLE_EQ(hi[nq + pole], 2.0);
  const TaskSpec bad = load_task_spec(write(std::string(kMinimal) + "initial_set: {joints: {Actuator1: [0, 1]}}\n"));
  EXPECT_THROW(bad.initial_box(plant, lo, hi), InputError);
}

TEST_F(BadTaskFile, UnknownInitialJointNamesTheField) {
  const TaskSpec t = load_task_spec(write(std::string(kMinimal) + "initial_state: {joints: {Hinge: 0.2}}\n"));
  models::Plant plant(t.plant_spec());
  try {
    t.apply_initial_state(plant);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("initial_state.joints.Hinge"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mcv::exec
