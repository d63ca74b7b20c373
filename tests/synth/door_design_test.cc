// The builtin designer's door design comes from the conversation alone (issue 11): the prompts state the hinge's
// radius only as its range, so the design for a door of true radius 0.35 m is byte-identical to the one for 0.5 m;
// and it is the compliant strategy (an arc task controller, a Cartesian stiffness with a null-space posture path).
// The certified, successful run is `mcverify synthesize --task tasks/open_door.yaml --certify` (benchmarks, CI).

#include <gtest/gtest.h>

#include <filesystem>
#include <regex>

#include "core/format.h"
#include "core/io.h"
#include "exec/task_spec.h"
#include "synth/builtin_designer.h"
#include "synth/synthesize.h"

namespace mcv::synth {
namespace {

std::string door_task_with_radius(const std::string& radius) {
  std::string text = read_text_file("tasks/open_door.yaml");
  const std::string key = "    radius: 0.5 ";
  const std::size_t at = text.find(key);
  EXPECT_NE(at, std::string::npos);
  text.replace(at, key.size(), "    radius: " + radius + " ");
  return text;
}

exec::TaskSpec task_from(const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / "mcv_door_design_test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "open_door.yaml").string();
  write_file_atomic(path, text);
  return exec::load_task_spec(path);
}

// The worst usage an actuator_limits finding names ("... (usage U)"), 0 when there is none.
double usage_in(const std::string& finding) {
  static const std::regex re(R"(actuator_limits[^\n]*\(usage ([0-9.eE+-]+)\))");
  std::smatch m;
  return std::regex_search(finding, m, re) ? std::stod(m.str(1)) : 0.0;
}

SynthesisResult design_for(const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / "mcv_door_design_test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "open_door.yaml").string();
  write_file_atomic(path, text);
  const exec::TaskSpec task = exec::load_task_spec(path);
  BuiltinDesigner designer;
  SynthesisOptions o;
  o.certify = false;  // the design and the words it was made from; certification is the CLI run's
  return synthesize(task, text, designer, o);
}

TEST(DoorDesign, TheTrueRadiusNeverReachesTheDesigner) {
  const SynthesisResult a = design_for(door_task_with_radius("0.5"));
  const SynthesisResult b = design_for(door_task_with_radius("0.35"));
  EXPECT_EQ(a.design_text, b.design_text);
  for (const char* part : {"CartesianInterpolationController(", "center=np.array([0.8, -0.2, 0.5])",
                           "CartesianStiffnessController(", "nullspace_stiffness=", "def nullspace_posture(task_progress)",
                           "tracking_model = setup_arm_model(arm_type)"})
    EXPECT_NE(a.design_text.find(part), std::string::npos) << part << "\n" << a.design_text;
  // The words the designer got: the range, no hinge frame among the body poses.
  const exec::TaskSpec task = exec::load_task_spec("tasks/open_door.yaml");
  const std::string words = task_in_words(task, make_compile_context(task));
  EXPECT_NE(words.find("the radius r only known to lie in [0.3, 0.5] m"), std::string::npos) << words;
  EXPECT_NE(words.find("Actuator6 [-2.23, 2.23] rad"), std::string::npos) << words;
  EXPECT_EQ(make_compile_context(task).sample.body_poses.count("Door"), 0u);
}

// The parameter rounds' rule for actuator_limits on a real refutation: a first design timed for three times the
// joints' velocity limits (set_door_speed_budget) is refuted from the task's initial state; the rule times the arc
// for the measured excess (longer, up to what the run leaves) and damps the catch-up after the latch, and the
// next design's worst joint-speed usage, measured by the same obligation, is lower. Samples cut to 2 per sampled
// obligation at confidence 0.6 (the rule is under test, not the bound); about 3 minutes on one core.
TEST(DoorDesign, AnActuatorLimitsRefutationSlowsTheArcAndTheJointsFollow) {
  std::string text = read_text_file("tasks/open_door.yaml");
  const std::string key = "  task_success: {samples: 20, confidence: 0.99}";
  const std::size_t at = text.find(key);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, key.size(), "  task_success: {samples: 2, confidence: 0.6}");
  const exec::TaskSpec task = task_from(text);
  BuiltinDesigner designer;
  designer.set_door_speed_budget(3.0);
  SynthesisOptions o;
  o.max_parameter_rounds = 2;
  o.certify_options.threads = 2;
  const SynthesisResult r = synthesize(task, text, designer, o);
  const reports::DialogueRecord& p = r.dialogues.back();
  ASSERT_EQ(p.name, "parameters");
  ASSERT_EQ(p.repair_rounds.size(), 2u);
  double first = 0.0;
  for (const std::string& f : p.repair_rounds[0].findings_sent) first = std::max(first, usage_in(f));
  EXPECT_GT(first, 1.0) << "the bold design must be refuted by actuator_limits";
  ASSERT_TRUE(r.evaluation.has_value());
  double second = 0.0;
  for (const verify::Obligation& ob : r.evaluation->certification.obligations)
    if (ob.name == "actuator_limits") second = std::max(usage_in("actuator_limits " + ob.message), 1e-9);
  EXPECT_GT(second, 0.0) << "actuator_limits must have run on the retimed design";
  EXPECT_LT(second, first);
  // Here the retimed, better damped design is within every limit: certified, and the gated run opens the door.
  EXPECT_EQ(r.exit_code, 0) << r.verdict;
  EXPECT_GT(designer.door_open_time(), 5.0);  // the bold design's arc was kMinOpenTime-ish (3-4 s)
  EXPECT_NE(r.design_text.find("duration=" + format_number(designer.door_open_time(), 9)), std::string::npos);
}

}  // namespace
}  // namespace mcv::synth
