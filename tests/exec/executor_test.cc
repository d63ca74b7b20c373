// Executor basics on the real plant: gravity compensation through JointStiffnessController holds the home pose,
// option validation, and the trajectory files.

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/interrupt.h"
#include "controllers/arm_controllers.h"
#include "exec/executor.h"

namespace mcv::exec {
namespace {

ControlSystem hold_system(models::ArmType arm, const controllers::JointStiffnessGains& gains) {
  const controllers::ArmModel model = controllers::setup_arm_model(models::to_string(arm));
  const Eigen::VectorXd home = models::home_configuration(arm);
  return ControlSystem(nullptr, {}, std::make_unique<controllers::JointStiffnessController>(model, gains),
                       [home](const models::Measurements&, const PortValues&) {
                         PortValues p;
                         p["q_desired"] = home;
                         return p;
                       });
}

// Issue 3: gravity compensation holds the home pose for 5 s within 1e-3 rad.
constexpr double kHoldTolerance = 1e-3;  // rad

class HoldHome : public ::testing::TestWithParam<std::tuple<models::ArmType, bool>> {};

TEST_P(HoldHome, FiveSecondsWithin1mrad) {
  const auto [arm, zero_gains] = GetParam();
  models::PlantSpec spec;
  spec.arm = arm;
  models::Plant plant(spec);
  const Eigen::VectorXd home = models::home_configuration(arm);
  plant.set_q(home);
  controllers::JointStiffnessGains gains;
  if (zero_gains) {  // pure gravity (and Coriolis, damping) compensation, no spring at all
    gains.joint_stiffness = Eigen::VectorXd::Zero(plant.n_arm());
    gains.joint_damping = Eigen::VectorXd::Zero(plant.n_arm());
  }
  RunOptions o;
  o.duration = 5.0;
  const RunResult r = run(hold_system(arm, gains), plant, o);
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  double worst = 0.0;
  for (const auto& s : r.trajectory.samples) worst = std::max(worst, (s.q - home).cwiseAbs().maxCoeff());
  EXPECT_LT(worst, kHoldTolerance);
  EXPECT_NEAR(plant.time(), 5.0, 1e-12);
}

INSTANTIATE_TEST_SUITE_P(Arms, HoldHome,
                         ::testing::Combine(::testing::Values(models::ArmType::kKinovaGen3,
                                                              models::ArmType::kFrankaPanda),
                                            ::testing::Bool()));

TEST(Executor, RejectsBadOptionsAndMismatchedSystems) {
  models::Plant gen3{models::PlantSpec{}};
  const ControlSystem system = hold_system(models::ArmType::kKinovaGen3, {});
  RunOptions o;
  o.control_period = 0.0;
  EXPECT_THROW(run(system, gen3, o), InputError);
  o.control_period = 1e-3;
  o.duration = -1.0;
  EXPECT_THROW(run(system, gen3, o), InputError);
  EXPECT_THROW(ControlSystem(nullptr, {}, nullptr, {}), InputError);
}

TEST(Executor, ConverterErrorsNameTheConverter) {
  const controllers::ArmModel model = controllers::setup_arm_model("kinova_gen3");
  const ControlSystem bad(nullptr, {}, std::make_unique<controllers::IdentityController>(model),
                          [](const models::Measurements&, const PortValues&) {
                            PortValues p;
                            p["tau"] = Eigen::VectorXd::Zero(3);  // wrong size
                            return p;
                          });
  models::Plant plant{models::PlantSpec{}};
  try {
    run(bad, plant, {});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("IdentityController: input port \"tau\" has 3 entries, expected 7"),
              std::string::npos)
        << e.what();
    // ... and where the plant was when it happened.
    EXPECT_NE(std::string(e.what()).find("(at t = 0 s, with the plant at q = ["), std::string::npos) << e.what();
  }
}

// Every evaluation of a design stops at its time budget, not only runs: the converters are the design's code, and
// an obligation that evaluates the control system in its own loop (plant_stability's look at every tick of the
// duration) went on for minutes past its budget before each converter call was a check point.
TEST(ControlSystemStep, AnExpiredBudgetStopsTheNextConverterCall) {
  const ControlSystem system = hold_system(models::ArmType::kKinovaGen3, controllers::JointStiffnessGains{});
  models::Plant plant{models::PlantSpec{}};
  models::Measurements y;
  plant.measurements(y);
  ControlSystem::Workspace ws = system.make_workspace();
  EXPECT_NO_THROW(system.step(y, system.initial_state(), ws));
  const ScopedDeadline expired(1e-9);
  while (!deadline_passed()) {
  }
  try {
    system.step(y, system.initial_state(), ws);
    FAIL() << "expected BudgetExhausted";
  } catch (const BudgetExhausted& e) {
    EXPECT_NE(std::string(e.what()).find("a call of the design's tracking converter"), std::string::npos) << e.what();
  }
}

TEST(Executor, RecordsTicksAtTheControlRate) {
  models::Plant plant{models::PlantSpec{}};
  RunOptions o;
  o.control_period = 2e-3;
  o.duration = 0.1;
  const RunResult r = run(hold_system(models::ArmType::kKinovaGen3, {}), plant, o);
  ASSERT_EQ(r.trajectory.samples.size(), 50u);
  for (std::size_t k = 0; k < r.trajectory.samples.size(); ++k) {
    EXPECT_NEAR(r.trajectory.samples[k].time, 2e-3 * static_cast<double>(k), 1e-12);
  }
  const Json j = r.trajectory.to_json();
  EXPECT_EQ(j.at("saturated").at(0).size(), 7u);
  EXPECT_EQ(j.at("task_state").at(0).size(), 0u);  // no task controller
}

}  // namespace
}  // namespace mcv::exec
