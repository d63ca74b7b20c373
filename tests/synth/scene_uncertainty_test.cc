// Scene uncertainty (TaskSpec::uncertainty): the run obligations draw each sample's scene values with its initial
// state and run it on a plant of that scene (CertificationContext::run_set, task_of, run_from), with the stored
// balance design (tests/synth/data/balance_design.py) on the quick balance task and a declared pole-mass range.
// A narrow range around the scene's value is certified and the checker, re-deriving the set from the task,
// agrees; a range reaching poles twenty times heavier than the one the design was made for is refuted, and the
// counterexample names the scene it ran on; a certificate made without the uncertainty fails the check against
// the task that declares it (the set it sampled is not the task's).

#include <gtest/gtest.h>

#include "core/io.h"
#include "exec/obligation.h"
#include "exec/obligations/registry.h"
#include "exec/sampled_obligation.h"
#include "synth/certify.h"
#include "synth/design.h"
#include "synth/design_compiler.h"

#include "test_util.h"

namespace mcv::synth {
namespace {

constexpr const char* kDesign = "tests/synth/data/balance_design.py";

exec::TaskSpec with_pole_mass_range(double lower, double upper) {
  exec::TaskSpec t = testing::quick_task();
  t.uncertainty = {{"pole_mass", lower, upper}};
  return t;
}

struct Discharged {
  verify::Obligation success, limits;
  std::vector<std::string> recheck_mismatches;  // task_success's, by a checker on `check_task`
};

Discharged discharge(const exec::TaskSpec& task, const exec::TaskSpec& check_task) {
  const CompileContext ctx = make_compile_context(testing::quick_task());  // the design knows the nominal scene
  const CompiledDesign d = compile_design(Design::from_canonical_text(read_text_file(kDesign), kDesign), ctx);
  exec::CertificationSettings s;
  s.threads = 2;
  s.stream = exec::SampleStream::kDialogue;
  s.dialogue_seed = 5;
  const exec::DesignUnderTest dut = design_under_test(d, ctx);
  exec::CertificationContext c(dut, task, s);
  Discharged out;
  out.success = exec::task_success_obligation().discharge(c);
  out.limits = exec::actuator_limits_obligation().discharge(c);
  exec::CertificationContext checker(dut, check_task, s);
  exec::AuditOptions audit;
  audit.seed = 11;
  out.recheck_mismatches = exec::task_success_obligation().recheck(checker, out.success, audit).mismatches;
  return out;
}

TEST(SceneUncertainty, ANarrowPoleMassRangeIsCertifiedAndTheCheckerAgrees) {
  const exec::TaskSpec task = with_pole_mass_range(0.009, 0.011);
  const Discharged d = discharge(task, task);
  EXPECT_EQ(d.success.status, verify::ObligationStatus::kCertified) << d.success.message;
  EXPECT_NE(d.success.message.find("with the scene's uncertain pole_mass in [0.009, 0.011]"), std::string::npos)
      << d.success.message;
  // The stated set has the scene coordinate, its range last.
  const Json& set = d.success.settings.at("initial_set");
  EXPECT_EQ(set.at("coordinates").back(), "scene.pole_mass");
  EXPECT_EQ(set.at("lower").back(), 0.009);
  EXPECT_EQ(set.at("upper").back(), 0.011);
  EXPECT_EQ(d.limits.settings.at("initial_set"), set);  // actuator_limits draws the same states
  EXPECT_TRUE(d.recheck_mismatches.empty()) << d.recheck_mismatches.front();
}

TEST(SceneUncertainty, HeavyPolesInTheRangeAreRefutedNamingTheScene) {
  const Discharged d = discharge(with_pole_mass_range(0.01, 0.3), testing::quick_task());
  ASSERT_EQ(d.success.status, verify::ObligationStatus::kRefuted) << d.success.message;
  EXPECT_NE(d.success.message.find("(scene: pole_mass = "), std::string::npos) << d.success.message;
  ASSERT_TRUE(d.success.counterexample.has_value());
  const double m = d.success.counterexample->initial_state[d.success.counterexample->initial_state.size() - 1];
  EXPECT_GT(m, 0.01);
  EXPECT_LE(m, 0.3);
}

TEST(SceneUncertainty, ACertificateOverTheNominalSceneFailsAgainstATaskThatDeclaresUncertainty) {
  const exec::TaskSpec declared = with_pole_mass_range(0.009, 0.011);
  const Discharged d = discharge(testing::quick_task(), declared);
  EXPECT_EQ(d.success.status, verify::ObligationStatus::kCertified) << d.success.message;
  EXPECT_FALSE(d.recheck_mismatches.empty());
}

}  // namespace
}  // namespace mcv::synth
