// The actuator_limits obligation (exec/obligations/actuator_limits.cpp) on the real Simbody plant with the builtin
// designer's balance design: the run from the task's 0.1 rad start drives Actuator5 past its URDF velocity limit
// (1.2218 rad/s) and is refuted naming the joint, the time and the rate; from a gentler start the same design
// stays inside every limit and is certified. Which tasks bring it: open_door's kind does, balance's does not yet
// (and the outcome says so).

#include <gtest/gtest.h>

#include <algorithm>

#include "core/io.h"
#include "exec/obligation.h"

#include "exec/obligations/registry.h"
#include "synth/certify.h"
#include "synth/design.h"
#include "synth/design_compiler.h"

#include "test_util.h"

namespace mcv::synth {
namespace {

constexpr const char* kDesign = "tests/synth/data/balance_design.py";

verify::Obligation discharge_limits(const exec::TaskSpec& task) {
  const CompileContext ctx = make_compile_context(task);
  const CompiledDesign d = compile_design(Design::from_canonical_text(read_text_file(kDesign), kDesign), ctx);
  exec::CertificationSettings s;
  s.threads = 2;
  s.stream = exec::SampleStream::kDialogue;  // a screening draw: the outcome, not the bound, is under test
  s.dialogue_seed = 3;
  const exec::DesignUnderTest dut = design_under_test(d, ctx);  // the context keeps a reference: not a temporary
  exec::CertificationContext c(dut, task, s);
  return exec::actuator_limits_obligation().discharge(c);
}

TEST(ActuatorLimits, CatchingThePoleFromTheTasksStartExceedsTheWristsVelocityLimit) {
  const verify::Obligation ob = discharge_limits(testing::quick_task());
  EXPECT_EQ(ob.status, verify::ObligationStatus::kRefuted) << ob.message;
  EXPECT_NE(ob.message.find("run from the task's initial state"), std::string::npos) << ob.message;
  EXPECT_NE(ob.message.find("Actuator5"), std::string::npos) << ob.message;
  EXPECT_NE(ob.message.find("velocity limit 1.2218 rad/s"), std::string::npos) << ob.message;
}

TEST(ActuatorLimits, AGentlerStartStaysInsideEveryLimit) {
  exec::TaskSpec task = testing::quick_task();
  task.initial_joints["PolePin"] = 0.02;  // a fifth of the tilt: a gentler catch, slower joints
  task.initial_set.joints["PolePin"] = {-0.02, 0.02};  // rad
  task.initial_set.joint_velocities["PolePin"] = {-0.01, 0.01};  // rad/s
  const verify::Obligation ob = discharge_limits(task);
  EXPECT_EQ(ob.status, verify::ObligationStatus::kCertified) << ob.message;
  // Every sample's value is its worst usage of a limit: inside means at most 1, and the catch uses a good part.
  for (const Json& v : ob.evidence.at("outcomes").at("values")) {
    EXPECT_LE(v.get<double>(), 1.0);
    EXPECT_GT(v.get<double>(), 0.05);
  }
}

// actuator_limits draws task_success's samples (the same runs), so a certification simulates each run once: the
// two obligations state the same seed and sample count, and the context holds N + 1 runs (the samples and the
// task's initial state), not 2 (N + 1).
TEST(ActuatorLimits, SharesTaskSuccesssRunsAndSamples) {
  exec::TaskSpec task = testing::quick_task();
  task.initial_joints["PolePin"] = 0.02;
  task.initial_set.joints["PolePin"] = {-0.02, 0.02};  // rad
  task.initial_set.joint_velocities["PolePin"] = {-0.01, 0.01};  // rad/s
  const CompileContext ctx = make_compile_context(task);
  const CompiledDesign d = compile_design(Design::from_canonical_text(read_text_file(kDesign), kDesign), ctx);
  exec::CertificationSettings s;
  s.threads = 2;
  s.stream = exec::SampleStream::kDialogue;
  s.dialogue_seed = 3;
  const exec::DesignUnderTest dut = design_under_test(d, ctx);  // the context keeps a reference: not a temporary
  exec::CertificationContext c(dut, task, s);
  const verify::Obligation success = exec::task_success_obligation().discharge(c);
  const std::size_t runs = c.runs_simulated();
  const verify::Obligation limits = exec::actuator_limits_obligation().discharge(c);
  EXPECT_EQ(success.status, verify::ObligationStatus::kCertified) << success.message;
  EXPECT_EQ(limits.status, verify::ObligationStatus::kCertified) << limits.message;
  EXPECT_EQ(limits.settings.at("seed"), success.settings.at("seed"));
  EXPECT_EQ(limits.settings.at("samples"), success.settings.at("samples"));
  EXPECT_EQ(runs, limits.settings.at("samples").get<std::size_t>() + 1);
  EXPECT_EQ(c.runs_simulated(), runs);  // actuator_limits simulated nothing new
  EXPECT_NE(limits.settings.at("samples_of").get<std::string>().find("task_success"), std::string::npos);
}

TEST(ActuatorLimits, BroughtByTheDoorsKindAndReportedAsNotRequiredForBalance) {
  const CompileContext ctx = make_compile_context(testing::quick_task());
  const CompiledDesign d = compile_design(Design::from_canonical_text(read_text_file(kDesign), kDesign), ctx);
  const exec::DesignUnderTest dut = design_under_test(d, ctx);
  const std::vector<std::string> balance = exec::required_obligations(dut, testing::quick_task());
  EXPECT_EQ(std::count(balance.begin(), balance.end(), "actuator_limits"), 0);
  bool listed = false;
  for (const exec::NotRequired& n : exec::not_required_obligations(dut, testing::quick_task()))
    if (n.name == "actuator_limits") {
      listed = true;
      EXPECT_NE(n.reason.find("tasks of kind open_door"), std::string::npos) << n.reason;
      EXPECT_NE(n.reason.find("bring it, this task is of kind balance"), std::string::npos) << n.reason;
    }
  EXPECT_TRUE(listed);
  exec::TaskSpec door = testing::quick_task();
  door.success_kind = "open_door";  // required_obligations reads only the kind
  const std::vector<std::string> required = exec::required_obligations(dut, door);
  EXPECT_EQ(std::count(required.begin(), required.end(), "actuator_limits"), 1);
}

}  // namespace
}  // namespace mcv::synth
