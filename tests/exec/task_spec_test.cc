// Task specifications: tasks/balance.yaml loads with the numbers; bad files fail naming file and field.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "core/error.h"
#include "core/io.h"
#include "exec/task_spec.h"

namespace mcv::exec {
namespace {

// Generalisation parameters come from the task's scene elements (their registered parameters), not a list.
TEST(TaskSpec, TheDoorsGeneralisationRangesAreItsSceneParameters) {
  const TaskSpec t = load_task_spec("tasks/open_door.yaml");
  ASSERT_EQ(t.generalisation.size(), 3u);
  EXPECT_EQ(t.generalisation[1].parameter, "radius");
  const std::vector<std::string> known = generalisation_parameters(t.scene);
  for (const char* k : {"initial_pole_angle", "handle_height", "radius", "mass", "catch_torque"})
    EXPECT_NE(std::find(known.begin(), known.end(), k), known.end()) << k;
  EXPECT_EQ(std::find(known.begin(), known.end(), "grasped"), known.end());  // a flag: nothing to draw
  const std::vector<std::string> balance = generalisation_parameters(load_task_spec("tasks/balance.yaml").scene);
  EXPECT_EQ(std::find(balance.begin(), balance.end(), "radius"), balance.end());
}

TEST(TaskSpec, BalanceFile) {
  const TaskSpec t = load_task_spec("tasks/balance.yaml");
  EXPECT_EQ(t.name, "balance");
  EXPECT_FALSE(t.description.empty());
  EXPECT_EQ(t.robot, models::ArmType::kKinovaGen3);
  ASSERT_NE(t.scene.find<models::CartPoleSpec>(), nullptr);
  EXPECT_DOUBLE_EQ(t.scene.find<models::CartPoleSpec>()->cart_mass, 0.1);
  EXPECT_DOUBLE_EQ(t.scene.find<models::CartPoleSpec>()->pole_mass, 0.01);
  EXPECT_DOUBLE_EQ(t.scene.find<models::CartPoleSpec>()->pole_length, 0.25);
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
  EXPECT_EQ(t.scene.find<models::CartPoleSpec>(), nullptr);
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
  expect_error(std::string(kMinimal) + "generalisation: {ranges: {pole_mass: [0.5, 0.1]}}\nscene: {cart_pole: {}}\n",
               "field \"generalisation.ranges.pole_mass\" (line 5): expected [lower, upper] with lower <= upper");
  expect_error(std::string(kMinimal) + "obligations: {riccati: {confidence: 1.5}}\n",
               "field \"obligations.riccati.confidence\" (line 5): 1.5 is not a confidence 1 - beta in (0.5, 1)");
  expect_error("name: [unclosed\n", "line");
}

TEST_F(BadTaskFile, ObligationsAndInitialSetAreStrict) {
  expect_error(std::string(kMinimal) + "obligations: {region_of_atraction: {samples: 5}}\n",
               "field \"obligations.region_of_atraction\" (line 5): unknown obligation (known: interface,");
  expect_error(std::string(kMinimal) + "obligations: {task_sucess: {samples: 5}}\n",
               "field \"obligations.task_sucess\" (line 5): unknown obligation; did you mean \"task_success\"?");
  expect_error(std::string(kMinimal) + "obligations: {task_success: {samples: 5, confidnce: 0.9}}\n",
               "field \"obligations.task_success.confidnce\" (line 5): unknown key; did you mean \"confidence\"? "
               "(known: samples, confidence)");
  expect_error(std::string(kMinimal) + "obligations: {task_success: {horizon: 3}}\n",
               "field \"obligations.task_success.horizon\"");  // task_success runs the task's duration
  expect_error(std::string(kMinimal) + "obligations: {riccati: {tolerance: 3}}\n",
               "field \"obligations.riccati.tolerance\"");      // riccati has no tolerance setting
  expect_error(std::string(kMinimal) + "obligations: {task_success: {samples: 3000000000}}\n",
               "field \"obligations.task_success.samples\" (line 5): expected a positive integer of at most 1000000 "
               "(the documented maximum sample count), found \"3000000000\"");
  expect_error(std::string(kMinimal) + "obligations: {task_success: {samples: 1e12}}\n",
               "expected a positive integer of at most 1000000");
  expect_error(std::string(kMinimal) + "obligations: {task_success: {samples: 2.5}}\n",
               "field \"obligations.task_success.samples\"");
  expect_error(std::string(kMinimal) + "initial_set: {arm_positon: 0.1}\n", "field \"initial_set.arm_positon\"");
  expect_error(std::string(kMinimal) + "initial_set: {joints: {PolePin: [0.2, -0.2]}}\n",
               "field \"initial_set.joints.PolePin\"");
}

// Every level is strict: an unknown key names itself, its line and the closest known key, and nothing is
// silently ignored (each of these used to load and run on the defaults).
TEST_F(BadTaskFile, UnknownKeysAtEveryLevelNameTheClosestKnownKey) {
  expect_error(std::string(kMinimal) + "duraton: 3\n",
               "field \"duraton\" (line 5): unknown key; did you mean \"duration\"? (known: name, description,");
  expect_error(std::string(kMinimal) + "scene: {cart_pole: {pole_mas: 0.5}}\n",
               "field \"scene.cart_pole.pole_mas\" (line 5): unknown key; did you mean \"pole_mass\"?");
  expect_error(std::string(kMinimal) + "scene:\n  cartpole: {}\n",
               "field \"scene.cartpole\" (line 6): unknown key; did you mean \"cart_pole\"?");
  expect_error(std::string(kMinimal) + "scene: {boxes: [{name: b, center: [0, 0, 0], size: [1, 1, 1], colour: red}]}\n",
               "field \"scene.boxes[0].colour\" (line 5): unknown key (known: name, center, size)");
  expect_error(std::string(kMinimal) + "initial_state: {arms: home}\n",
               "field \"initial_state.arms\" (line 5): unknown key; did you mean \"arm\"?");
  expect_error("name: t\ndescription: d\nrobot: kinova_gen3\nsuccess: {kind: balance, angle_tolerence: 0.1}\n",
               "field \"success.angle_tolerence\" (line 4): unknown key; did you mean \"angle_tolerance\"?");
  expect_error("name: t\ndescription: d\nrobot: kinova_gen3\nsuccess: {kind: balanse}\n",
               "field \"success.kind\" (line 4): unknown kind \"balanse\"; did you mean \"balance\"?");
  expect_error(std::string(kMinimal) + "generalisation: {trails: 3}\n",
               "field \"generalisation.trails\" (line 5): unknown key; did you mean \"trials\"?");
  expect_error(std::string(kMinimal) + "generalisation: {ranges: {pole_mas: [0.1, 0.2]}}\nscene: {cart_pole: {}}\n",
               "field \"generalisation.ranges.pole_mas\" (line 5): unknown parameter; did you mean \"pole_mass\"?");
  expect_error(std::string(kMinimal) + "initial_set: {arm_positon: 0.1}\n",
               "field \"initial_set.arm_positon\" (line 5): unknown key; did you mean \"arm_position\"?");
  expect_error("name: t\ndescription: d\nrobot: kinova_gen4\nsuccess: {kind: balance}\n",
               "field \"robot\" (line 3): unknown robot \"kinova_gen4\"; did you mean \"kinova_gen3\"?");
  // A key far from every known one gets the list only.
  expect_error(std::string(kMinimal) + "colour: red\n", "field \"colour\" (line 5): unknown key (known: name,");
}

// "confidence" is 1 - beta; a value at or below 0.5 is almost certainly a beta and is refused with that said.
TEST_F(BadTaskFile, ConfidenceIsOneMinusBeta) {
  expect_error(std::string(kMinimal) + "obligations: {task_success: {confidence: 0.01}}\n",
               "field \"obligations.task_success.confidence\" (line 5): 0.01 is not a confidence above 0.5; "
               "\"confidence\" is 1 - beta");
  expect_error(std::string(kMinimal) + "obligations: {task_success: {confidence: 0.01}}\n",
               "write confidence 0.99");
  expect_error(std::string(kMinimal) + "obligations: {task_success: {confidence: 1}}\n",
               "1 is not a confidence 1 - beta in (0.5, 1)");
  const TaskSpec t = load_task_spec(write(std::string(kMinimal) + "obligations: {task_success: {confidence: 0.999}}\n"));
  EXPECT_DOUBLE_EQ(t.obligations.at("task_success").confidence, 0.999);
}

// A sampled claim whose settings cannot give epsilon < 1 would say nothing: the task is refused at load time.
TEST_F(BadTaskFile, SampledClaimsMustBoundSomething) {
  // ln(1/0.01) = 4.6: 4 samples at 0.99 give epsilon 1.15.
  expect_error(std::string(kMinimal) + "obligations: {task_success: {samples: 4, confidence: 0.99}}\n",
               "field \"obligations.task_success\" (line 5): 4 samples at confidence 0.99 bound the violation "
               "probability only by epsilon = ln(1/beta)/N = 1.15129 >= 1, which says nothing: ask for at least 5 "
               "samples or a lower confidence");
  const TaskSpec t = load_task_spec(write(std::string(kMinimal) + "obligations: {task_success: {samples: 5}}\n"));
  EXPECT_EQ(t.obligations.at("task_success").samples, 5);
  // Obligations that do not sample (interface checks a finite set of states) take any count.
  EXPECT_NO_THROW(load_task_spec(write(std::string(kMinimal) + "obligations: {interface: {samples: 1}}\n")));
}

// Overflowing and absurd numbers are input errors naming the field, never a crash or a hang.
TEST_F(BadTaskFile, BoundsAreDocumented) {
  expect_error(std::string(kMinimal) + "generalisation: {trials: 3000000000}\n",
               "field \"generalisation.trials\" (line 5): expected a positive integer of at most 1000000");
  expect_error(std::string(kMinimal) + "duration: 1e400\n", "field \"duration\" (line 5): expected a finite number");
  expect_error(std::string(kMinimal) + "duration: 1e9\n",
               "field \"duration\" (line 5): 1e+09 s at 1000 Hz is more than 3.6e+06 control ticks");
  expect_error(std::string(kMinimal) + "control_rate: 1e9\n", "field \"control_rate\" (line 5): expected at most 100000 Hz");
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
  const TaskSpec typo = load_task_spec(write(std::string(kMinimal) + "scene: {cart_pole: {}}\n" +
                                             "initial_state: {joints: {PolPin: 0.2}}\n"));
  models::Plant cart_pole(typo.plant_spec());
  try {
    typo.apply_initial_state(cart_pole);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown joint \"PolPin\"; did you mean \"PolePin\"?"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace mcv::exec

namespace mcv::exec {
namespace {

// uncertainty: the scene ranges the run obligations sample. Each contains the scene's value; its ends must be
// scenes the element admits (the door's true radius inside the radius range the task states); scene parameters
// only, with the closest known one for a misspelt key.
TEST_F(BadTaskFile, UncertaintyRangesAreSceneParametersThatContainTheScenesValue) {
  const std::string door = read_text_file("tasks/open_door.yaml");
  const TaskSpec t = load_task_spec(write(door + "uncertainty: {radius: [0.3, 0.5], mass: [0.5, 5]}\n"));
  ASSERT_EQ(t.uncertainty.size(), 2u);
  EXPECT_EQ(t.uncertainty[0].parameter, "radius");
  EXPECT_EQ(t.scene_values(), Eigen::Vector2d(0.5, 1.0));
  const TaskSpec light = t.with_scene_values(Eigen::Vector2d(0.3, 0.5));
  EXPECT_EQ(light.scene.find<models::DoorSpec>()->radius, 0.3);
  EXPECT_EQ(light.scene.find<models::DoorSpec>()->mass, 0.5);
  EXPECT_EQ(t.scene.find<models::DoorSpec>()->radius, 0.5);  // the task itself unchanged
  EXPECT_THROW(t.with_scene_values(Eigen::Vector2d(0.6, 1.0)), InputError);  // beyond the stated range
  expect_error(door + "uncertainty: {radius: [0.3, 0.45]}\n",
               "field \"uncertainty.radius\" (line 93): expected a range containing the scene's value 0.5");
  expect_error(door + "uncertainty: {radius: [0.3, 0.6]}\n",
               "expected ends that are admissible scenes: scene.door.radius: expected the true radius inside the "
               "stated range [0.3, 0.5] m");
  expect_error(door + "uncertainty: {radus: [0.3, 0.5]}\n", "unknown scene parameter; did you mean \"radius\"?");
  expect_error(door + "uncertainty: {initial_pole_angle: [0, 0.1]}\n", "unknown scene parameter");
  expect_error(door + "uncertainty: {mass: [2, 1]}\n", "expected [lower, upper] with lower < upper");
}

}  // namespace
}  // namespace mcv::exec
