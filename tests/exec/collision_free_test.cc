// The collision_free obligation (exec/obligations/collision_free.cpp) on the pick-and-place task's real Gen3 plant
// (a 3 s version of tasks/pick_and_place.yaml, 3 samples at confidence 0.9: epsilon 0.77, the smallest count that
// bounds something, to keep the test short): a plain joint PD driving the gripper into the obstacle box is refuted
// naming the link, the obstacle, the time and the distance; the SafeController with the same target keeps the
// clearance in continuous time and is certified, and the checker agrees; holding home is certified and the
// checker refuses that certificate with altered evidence or without the obligation. The pick_and_place kind
// brings it.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iostream>

#include "controllers/arm_controllers.h"
#include "controllers/safe_controller.h"
#include "core/io.h"
#include "exec/obligation.h"
#include "exec/obligations/registry.h"
#include "exec/task_spec.h"
#include "models/ik.h"
#include "models/spatial.h"
#include "models/urdf_loader.h"

namespace mcv::exec {
namespace {

// tasks/pick_and_place.yaml, 3 s, with the collision_free settings of this test.
const TaskSpec& short_task() {
  static const TaskSpec t = [] {
    std::string text = read_text_file("tasks/pick_and_place.yaml");
    text.replace(text.find("duration: 20"), 12, "duration: 3");
    text += "  collision_free: {samples: 3, confidence: 0.9}\n";
    const std::string path = (std::filesystem::temp_directory_path() / "mcv_collision_free_task.yaml").string();
    std::ofstream(path) << text;
    return load_task_spec(path);
  }();
  return t;
}

// The end-effector frame (the last link's capsule) in its home orientation at the obstacle box's centre, 5 cm below
// its top: inside the box, by inverse kinematics from home.
Eigen::VectorXd q_inside_obstacle(const TaskSpec& task) {
  const auto* scene = task.scene.find<models::PickPlaceSpec>();
  models::Plant plant(task.plant_spec());
  task.apply_initial_state(plant);
  Eigen::Isometry3d X = models::transform_from_pose(plant.ee_pose());
  X.translation() = Eigen::Vector3d(scene->obstacle_x, scene->obstacle_y, scene->obstacle_height - 0.05);
  models::IkOptions o;
  o.max_iterations = 2000;
  const models::IkResult r = models::solve_ik(models::load_urdf(models::urdf_path(task.robot)), "end_effector_link",
                                              Eigen::Isometry3d::Identity(), X, models::home_configuration(task.robot), o);
  EXPECT_TRUE(r.converged);
  return r.q;
}

// A design whose tracking controller follows the constant joint target `q` (no task controller).
DesignUnderTest joint_target_design(const TaskSpec& task, const Eigen::VectorXd& q, bool safe) {
  models::Plant plant(task.plant_spec());
  task.apply_initial_state(plant);
  DesignUnderTest d;
  std::unique_ptr<const controllers::Controller> c;
  if (safe) {
    c = std::make_unique<controllers::SafeController>(controllers::setup_arm_with_objects_model("kinova_gen3", task.scene));
  } else {
    c = std::make_unique<controllers::JointStiffnessController>(controllers::setup_arm_model("kinova_gen3"));
  }
  d.tracking_controller_template = c->info().name;
  d.system = std::make_shared<const ControlSystem>(
      nullptr, TaskConverter(), std::move(c),
      [q](const models::Measurements&, const PortValues&) { return PortValues{{"q_desired", q}}; });
  d.task_model = controllers::setup_placeholder_model();
  d.tracking_converter_defs = {"q_desired"};
  d.sample = plant.measurements();
  return d;
}

struct Discharged {
  verify::Obligation ob;
  Recheck recheck;  // the checker's, on a certified outcome
};

Discharged discharge(const DesignUnderTest& d) {
  CertificationSettings s;
  s.threads = 2;
  s.design_sha256 = "design";
  s.task_sha256 = short_task().sha256;
  CertificationContext c(d, short_task(), s);
  Discharged out;
  out.ob = collision_free_obligation().discharge(c);
  std::cout << "collision_free: " << verify::to_string(out.ob.status) << " in " << out.ob.seconds
            << " s: " << out.ob.message << "\n";
  if (out.ob.status == verify::ObligationStatus::kCertified) {
    AuditOptions audit;
    audit.seed = 7;
    audit.threads = 2;
    out.recheck = collision_free_obligation().recheck(c, out.ob, audit);
  }
  return out;
}

TEST(CollisionFree, BroughtByThePickAndPlaceKind) {
  const DesignUnderTest d = joint_target_design(short_task(), models::home_configuration(short_task().robot), false);
  const std::vector<std::string> req = required_obligations(d, short_task());
  EXPECT_NE(std::find(req.begin(), req.end(), "collision_free"), req.end());
  EXPECT_NE(std::find(req.begin(), req.end(), "actuator_limits"), req.end());
}

TEST(CollisionFree, APlainJointPdIntoTheObstacleIsRefutedNamingLinkObstacleTimeAndDistance) {
  const Discharged r = discharge(joint_target_design(short_task(), q_inside_obstacle(short_task()), false));
  ASSERT_EQ(r.ob.status, verify::ObligationStatus::kRefuted) << r.ob.message;
  EXPECT_NE(r.ob.message.find("run from the task's initial state fails"), std::string::npos) << r.ob.message;
  EXPECT_NE(r.ob.message.find("_link to obstacle at t = "), std::string::npos) << r.ob.message;
  EXPECT_NE(r.ob.message.find("m below 0.03 m"), std::string::npos) << r.ob.message;
  ASSERT_TRUE(r.ob.counterexample.has_value());
  const verify::Counterexample& c = *r.ob.counterexample;
  EXPECT_GT(c.time, 0.0);
  EXPECT_LT(c.time, 3.0);
  EXPECT_GT(c.value, 0.0);  // the shortfall d_min - d, m
  EXPECT_EQ(c.state.size(), 14);
}

TEST(CollisionFree, TheSafeControllerWithTheSameTargetIsCertifiedAndTheCheckerAgrees) {
  const Discharged r = discharge(joint_target_design(short_task(), q_inside_obstacle(short_task()), true));
  ASSERT_EQ(r.ob.status, verify::ObligationStatus::kCertified) << r.ob.message;
  EXPECT_TRUE(r.recheck.mismatches.empty()) << r.recheck.mismatches.front();
  ASSERT_FALSE(r.recheck.verified.empty());
  // The filter held the arm near the obstacle: the closest approach is within 2 cm of d_min (value = d_min - d).
  EXPECT_GT(r.ob.evidence["initial_state_run"]["value"].get<double>(), -0.02);
  EXPECT_LE(r.ob.evidence["initial_state_run"]["value"].get<double>(), 0.0);
}

TEST(CollisionFree, TheCheckerRefusesAlteredEvidenceAndAMissingObligation) {
  const DesignUnderTest d = joint_target_design(short_task(), models::home_configuration(short_task().robot), false);
  const Discharged r = discharge(d);
  ASSERT_EQ(r.ob.status, verify::ObligationStatus::kCertified) << r.ob.message;
  ASSERT_TRUE(r.recheck.mismatches.empty()) << r.recheck.mismatches.front();
  CertificationSettings s;
  s.threads = 2;
  s.design_sha256 = "design";
  s.task_sha256 = short_task().sha256;
  CertificationContext c(d, short_task(), s);
  AuditOptions audit;
  audit.threads = 2;
  // A clearer run from the initial state than the one simulated.
  verify::Obligation tampered = r.ob;
  tampered.evidence["initial_state_run"]["value"] = -0.5;
  Recheck k = collision_free_obligation().recheck(c, tampered, audit);
  ASSERT_FALSE(k.mismatches.empty());
  EXPECT_NE(k.mismatches[0].find("run from the task's initial state re-simulated"), std::string::npos)
      << k.mismatches[0];
  // An altered sample value (every sample is audited: 3 < the audit's minimum of 8).
  tampered = r.ob;
  tampered.evidence["outcomes"]["values"][1] = -0.5;
  k = collision_free_obligation().recheck(c, tampered, audit);
  ASSERT_FALSE(k.mismatches.empty());
  EXPECT_NE(k.mismatches[0].find("audit: sample 1 re-simulated"), std::string::npos) << k.mismatches[0];
  // Another clearance than the task's.
  tampered = r.ob;
  tampered.settings["clearance"] = 0.01;
  k = collision_free_obligation().recheck(c, tampered, audit);
  ASSERT_FALSE(k.mismatches.empty());
  EXPECT_NE(k.mismatches[0].find("clearance"), std::string::npos) << k.mismatches[0];
  // The certificate without it.
  k = check_obligations(c, {}, audit);
  bool missing = false;
  for (const std::string& m : k.mismatches) missing |= m.rfind("collision_free: required", 0) == 0;
  EXPECT_TRUE(missing);
}

}  // namespace
}  // namespace mcv::exec
