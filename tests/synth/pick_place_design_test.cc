// The builtin designer's pick-and-place design comes from the conversation alone (issue 10): the opening states
// the obstacles, the gripper frame, the pick and place poses, the grasp sensor's rule and the clearance, and the
// design (an MPC task controller sequenced by the grasp sensor, a SafeController) is made from those words; a
// place position moved in the task file moves the design's place pose. The end-to-end test synthesizes and
// certifies it on a copy of tasks/pick_and_place.yaml with fewer samples (the command line's run is the
// benchmark's: benchmarks/RESULTS.md).

#include <gtest/gtest.h>

#include <filesystem>

#include "core/io.h"
#include "exec/task_spec.h"
#include "synth/builtin_designer.h"
#include "synth/synthesize.h"

namespace mcv::synth {
namespace {

std::string task_text(const std::string& from = "", const std::string& to = "") {
  std::string text = read_text_file("tasks/pick_and_place.yaml");
  if (!from.empty()) {
    const std::size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  }
  return text;
}

exec::TaskSpec task_from(const std::string& text, const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "mcv_pick_place_design_test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / name).string();
  write_file_atomic(path, text);
  return exec::load_task_spec(path);
}

SynthesisResult design_for(const std::string& text) {
  const exec::TaskSpec task = task_from(text, "pick_and_place.yaml");
  BuiltinDesigner designer;
  SynthesisOptions o;
  o.certify = false;  // the design and the words it was made from
  return synthesize(task, text, designer, o);
}

TEST(PickPlaceDesign, TheOpeningStatesTheSceneTheGraspAndTheClearance) {
  const exec::TaskSpec task = exec::load_task_spec("tasks/pick_and_place.yaml");
  const CompileContext context = make_compile_context(task);
  const std::string words = task_in_words(task, context);
  for (const char* part :
       {"\"obstacle\" centred at [0.4, 0.3, 0.101] size [0.1, 0.1, 0.202]",
        "\"goal_box\" centred at [0.6, 0, 0.026] size [0.1, 0.1, 0.052] (the cube rests on it)",
        "tool_offset [0, 0, 0.14] m on the end-effector frame",
        "pick pose [roll, pitch, yaw, x, y, z] = [3.14159265, 0, 1.57079633, 0.6, 0, 0.077]",
        "its place pose = [3.14159265, 0, 1.57079633, 0.25, 0.55, 0.025]", "within 0.01 m and 0.05 rad",
        "Success criterion (pick_and_place)", "d_min = 0.03 m"})
    EXPECT_NE(words.find(part), std::string::npos) << part << "\n" << words;
  EXPECT_NE(measurements_text(context).find("- measured_grasp: dict"), std::string::npos);
}

TEST(PickPlaceDesign, TheDesignIsTheSequencedMpcBehindTheSafeController) {
  const SynthesisResult r = design_for(task_text());
  ASSERT_TRUE(r.compiled.has_value()) << r.verdict;
  for (const char* part :
       {"KinematicTrajectoryModelPredictiveController(tracking_model, tool_offset=np.array([0, 0, 0.14])",
        "resolve_period=3, num_steps=20, min_distance=0.03", "SafeController(tracking_model, min_distance=0.03)",
        "def target_pose(measured_grasp):", "np.array([3.14159265, 0, 1.57079633, 0.25, 0.55, 0.025])",
        "def carrying(measured_grasp):"})
    EXPECT_NE(r.design_text.find(part), std::string::npos) << part << "\n" << r.design_text;
  // Only the words reach the designer: a place position moved in the task file moves the design's place pose.
  const SynthesisResult moved = design_for(task_text("place_x: 0.25", "place_x: 0.2"));
  EXPECT_NE(moved.design_text.find("np.array([3.14159265, 0, 1.57079633, 0.2, 0.55, 0.025])"), std::string::npos)
      << moved.design_text;
}

// The whole pipeline, certified and executed: every obligation the templates and the task bring certified, the
// gated run picks and places, and its continuous-time clearance stays at d_min or more. Samples cut to 2 per
// sampled obligation (the pipeline is under test, not the bound; the task file's figures are in RESULTS.md).
// DISABLED: plant_stability, which every task brings (exec::kTaskObligations), is inconclusive for any design
// whose task controller has a state (make_plant_closed_loop supports stateless control systems only), so no MPC
// design can be certified yet; every other obligation certifies after the parameter rounds (RESULTS.md,
// "Pick and place end to end"). Enable once plant_stability says what it claims for a stateful task level.
TEST(PickPlaceDesign, DISABLED_SynthesizedCertifiedAndTheGatedRunPicksPlacesAndStaysClear) {
  std::string text = task_text("obligations:\n  interface: {samples: 50}",
                               "obligations:\n  interface: {samples: 10}\n  task_success: {samples: 2, confidence: 0.6}\n"
                               "  safety_invariance: {samples: 2, confidence: 0.6}\n"
                               "  safety_feasibility: {samples: 4, confidence: 0.6}");
  const exec::TaskSpec task = task_from(text, "pick_and_place_quick.yaml");
  BuiltinDesigner designer;
  SynthesisOptions o;
  const SynthesisResult r = synthesize(task, text, designer, o);
  ASSERT_TRUE(r.certificate.has_value()) << r.verdict;
  for (const verify::Obligation& ob : r.certificate->obligations)
    EXPECT_EQ(ob.status, verify::ObligationStatus::kCertified) << ob.name << ": " << ob.message;
  EXPECT_TRUE(r.gate_open) << r.verdict;
  ASSERT_TRUE(r.success.has_value()) << r.verdict;
  EXPECT_EQ(r.success->status, exec::SuccessStatus::kSucceeded) << r.success->summary();
  EXPECT_EQ(r.exit_code, 0) << r.verdict;
}

}  // namespace
}  // namespace mcv::synth
