// The builtin designer's door design comes from the conversation alone (issue 11): the prompts state the hinge's
// radius only as its range, so the design for a door of true radius 0.35 m is byte-identical to the one for 0.5 m;
// and it is the compliant strategy (an arc task controller, a Cartesian stiffness with a null-space posture path).
// The certified, successful run is `mcverify synthesize --task tasks/open_door.yaml --certify` (benchmarks, CI).

#include <gtest/gtest.h>

#include <filesystem>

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

}  // namespace
}  // namespace mcv::synth
