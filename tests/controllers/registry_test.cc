// The template registry and the catalogue generated from it.

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <set>

#include "controllers/template.h"
#include "core/error.h"

namespace mcv::controllers {
namespace {

TEST(Registry, EveryTemplateOnceWithPortsAndObligations) {
  const std::set<std::string> expected = {
      "setup_linear_model", "setup_arm_model", "setup_arm_with_objects_model", "setup_placeholder_model",
      "LQRController", "PIDController", "PoseForceController", "CartesianStiffnessController",
      "JointStiffnessController", "IdentityController", "KinematicTrajectoryModelPredictiveController",
      "SafeController", "CartesianInterpolationController"};
  std::set<std::string> seen;
  for (const TemplateInfo& t : template_registry()) {
    EXPECT_TRUE(seen.insert(t.name).second) << "registered twice: " << t.name;
    EXPECT_FALSE(t.description.empty()) << t.name;
    EXPECT_FALSE(t.model_kind.empty()) << t.name;
    if (t.category == TemplateCategory::kController) {
      EXPECT_FALSE(t.inputs.empty()) << t.name;
      EXPECT_FALSE(t.outputs.empty()) << t.name;
      EXPECT_FALSE(t.obligations.empty()) << t.name;
    }
    for (const auto& a : t.arguments) EXPECT_FALSE(a.doc.empty()) << t.name << "." << a.name;
  }
  EXPECT_EQ(seen, expected);
  const TemplateInfo& lqr = find_template("LQRController");
  for (const char* o : {"riccati", "model_stability", "plant_stability", "model_fidelity", "task_convergence",
                        "interface"}) {
    EXPECT_NE(std::find(lqr.obligations.begin(), lqr.obligations.end(), o), lqr.obligations.end()) << o;
  }
}

TEST(Registry, UnknownTemplateListsTheNames) {
  try {
    find_template("MPCController");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("LQRController"), std::string::npos) << e.what();
  }
}

TEST(Registry, YamlCatalogueMatchesTheRegistry) {
  const YAML::Node doc = YAML::Load(catalogue_yaml());
  const YAML::Node list = doc["templates"];
  ASSERT_TRUE(list.IsSequence());
  ASSERT_EQ(list.size(), template_registry().size());
  for (std::size_t i = 0; i < list.size(); ++i) {
    const TemplateInfo& t = template_registry()[i];
    EXPECT_EQ(list[i]["name"].as<std::string>(), t.name);
    EXPECT_EQ(list[i]["description"].as<std::string>(), t.description);
    EXPECT_EQ(list[i]["arguments"].size(), t.arguments.size());
    EXPECT_EQ(list[i]["obligations"].size(), t.obligations.size());
  }
  const YAML::Node pf = list[6];
  ASSERT_EQ(pf["name"].as<std::string>(), "PoseForceController");
  EXPECT_EQ(pf["arguments"][1]["name"].as<std::string>(), "force_control_axis_mask");
  EXPECT_EQ(pf["arguments"][1]["shape"].as<std::string>(), "6");
  EXPECT_EQ(pf["inputs"][0]["name"].as<std::string>(), "target_pose");
  EXPECT_TRUE(pf["inputs"][2]["optional"].as<bool>());
  EXPECT_TRUE(list[4]["arguments"][0]["default"].IsNull());  // required argument: no default

  const Json j = catalogue_json();
  ASSERT_EQ(j.at("templates").size(), template_registry().size());
  EXPECT_EQ(j.at("templates").at(4).at("name"), "LQRController");
}

}  // namespace
}  // namespace mcv::controllers
