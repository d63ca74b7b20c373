// The actuator_limits obligation (exec/obligations/actuator_limits.cpp) on the real Simbody plant with the builtin
// designer's balance design without its velocity-weighted redundancy (the dynamically consistent inverse's joint
// motion): the run from the task's 0.1 rad start drives Actuator5 past its URDF velocity limit
// (1.2218 rad/s) and is refuted naming the joint, the time and the rate; from a gentler start the same design
// stays inside every limit and is certified, and so does the task's start with the velocity-weighted redundancy
// (the builtin designer's choice). Every arm skill's kind brings it.

#include <gtest/gtest.h>

#include <algorithm>

#include "core/error.h"
#include "core/io.h"
#include "exec/obligation.h"
#include "exec/sampled_obligation.h"

#include "exec/obligations/registry.h"
#include "synth/certify.h"
#include "synth/design.h"
#include "synth/design_compiler.h"

#include "test_util.h"

namespace mcv::synth {
namespace {

constexpr const char* kDesign = "tests/synth/data/balance_design.py";

// The stored design without its velocity-weighted redundancy: the dynamically consistent inverse's joint motion.
std::string inertia_weighted_design() {
  std::string text = read_text_file(kDesign);
  const std::string arg = ", velocity_weighted_redundancy=1";
  const std::size_t at = text.find(arg);
  if (at == std::string::npos) throw InputError(std::string(kDesign) + ": no velocity_weighted_redundancy argument");
  return text.erase(at, arg.size());
}

verify::Obligation discharge_limits(const exec::TaskSpec& task, const std::string& text) {
  const CompileContext ctx = make_compile_context(task);
  const CompiledDesign d = compile_design(Design::from_canonical_text(text, kDesign), ctx);
  exec::CertificationSettings s;
  s.threads = 2;
  s.stream = exec::SampleStream::kDialogue;  // a screening draw: the outcome, not the bound, is under test
  s.dialogue_seed = 3;
  const exec::DesignUnderTest dut = design_under_test(d, ctx);  // the context keeps a reference: not a temporary
  exec::CertificationContext c(dut, task, s);
  return exec::actuator_limits_obligation().discharge(c);
}

TEST(ActuatorLimits, CatchingThePoleFromTheTasksStartExceedsTheWristsVelocityLimit) {
  const verify::Obligation ob = discharge_limits(testing::quick_task(), inertia_weighted_design());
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
  const verify::Obligation ob = discharge_limits(task, inertia_weighted_design());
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

// The velocity-weighted redundancy of the pose/force controller (the builtin designer's choice, and the stored
// design's) keeps the catch from the task's start inside every limit.
TEST(ActuatorLimits, TheVelocityWeightedDesignCatchesThePoleInsideTheLimits) {
  const verify::Obligation ob = discharge_limits(testing::quick_task(), read_text_file(kDesign));
  EXPECT_EQ(ob.status, verify::ObligationStatus::kCertified) << ob.message;
  // Measured 0.967 of Actuator5's limit from the start (1.143 without the argument): a real margin, not a tie.
  EXPECT_LT(ob.evidence.at("initial_state_run").at("value").get<double>(), 0.99);
}

// The sampled mechanism never counts an outcome that could not be evaluated as a pass, whatever the claim set
// `passed` to (actuator_limits once set passed on a run that stopped early): a claim that says "passed" without
// evaluating anything is inconclusive, not certified, and its initial-state run is recorded as not passing.
class NeverEvaluatedClaim final : public exec::SampledClaim {
 public:
  std::unique_ptr<exec::SampleWorker> make_worker() const override { return std::make_unique<exec::SampleWorker>(); }
  exec::SampleOutcome evaluate(exec::SampleWorker&, const Eigen::VectorXd&) const override {
    exec::SampleOutcome o;
    o.passed = true;
    o.evaluated = false;
    o.what = "not evaluated";
    return o;
  }
  std::string claim_text() const override { return "nothing was evaluated"; }
};

class NeverEvaluatedObligation final : public exec::SampledObligation {
 public:
  const char* name() const override { return "never_evaluated"; }
  const char* summary() const override { return "a claim that passes without evaluating (test)"; }
  bool has_horizon() const override { return false; }
  bool checks_initial_state() const override { return true; }

 protected:
  std::unique_ptr<exec::SampledClaim> prepare(const exec::CertificationContext&, std::string&) const override {
    return std::make_unique<NeverEvaluatedClaim>();
  }
};

TEST(SampledMechanism, AnOutcomeThatWasNotEvaluatedIsNeverAPass) {
  const exec::TaskSpec task = testing::quick_task();
  const CompileContext ctx = make_compile_context(task);
  const CompiledDesign d = compile_design(Design::from_canonical_text(read_text_file(kDesign), kDesign), ctx);
  exec::CertificationSettings s;
  s.threads = 1;
  s.stream = exec::SampleStream::kDialogue;
  const exec::DesignUnderTest dut = design_under_test(d, ctx);
  exec::CertificationContext c(dut, task, s);
  const verify::Obligation ob = NeverEvaluatedObligation().discharge(c);
  EXPECT_EQ(ob.status, verify::ObligationStatus::kInconclusive) << ob.message;
  EXPECT_FALSE(ob.evidence.at("initial_state_run").at("passed").get<bool>());
  EXPECT_NE(ob.message.find("could not be evaluated"), std::string::npos) << ob.message;
}

// Every arm skill's kind brings actuator_limits: balance (the catch moves the wrist fast), open_door, wipe and
// pick_and_place.
TEST(ActuatorLimits, BroughtByEveryArmSkillsKind) {
  const CompileContext ctx = make_compile_context(testing::quick_task());
  const CompiledDesign d = compile_design(Design::from_canonical_text(read_text_file(kDesign), kDesign), ctx);
  const exec::DesignUnderTest dut = design_under_test(d, ctx);
  for (const char* kind : {"balance", "open_door", "pick_and_place", "wipe"}) {
    exec::TaskSpec task = testing::quick_task();
    task.success_kind = kind;  // required_obligations reads only the kind
    const std::vector<std::string> required = exec::required_obligations(dut, task);
    EXPECT_EQ(std::count(required.begin(), required.end(), "actuator_limits"), 1) << kind;
    for (const exec::NotRequired& n : exec::not_required_obligations(dut, task)) EXPECT_NE(n.name, "actuator_limits");
  }
}

}  // namespace
}  // namespace mcv::synth
