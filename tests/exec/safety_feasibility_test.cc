// The safety_feasibility obligation (exec/obligations/safety_feasibility.cpp) for the SafeController on the
// pick-and-place scene of the real Gen3: boundary states drawn from the certificate stream lie in the boundary
// layer -margin <= max phi <= 0; with a thousandth of the effort limits the exact LP finds the safe control set
// empty and names the pair and the state; with the robot's limits the outcome is what the exact LP decides on
// every sample, and a certified outcome is re-derived by the checker. Brought by the SafeController template.

#include <gtest/gtest.h>

#include <iostream>

#include "controllers/arm_controllers.h"
#include "controllers/safe_controller.h"
#include "exec/obligation.h"
#include "exec/obligations/registry.h"
#include "exec/task_spec.h"

namespace mcv::exec {
namespace {

constexpr int kSamples = 20;          // at confidence 0.9: epsilon = ln(10) / 20 = 0.115
constexpr double kConfidence = 0.9;

DesignUnderTest safe_design(const TaskSpec& task) {
  models::Plant plant(task.plant_spec());
  task.apply_initial_state(plant);
  const Eigen::VectorXd home = plant.q();
  DesignUnderTest d;
  d.system = std::make_shared<const ControlSystem>(
      nullptr, TaskConverter(),
      std::make_unique<controllers::SafeController>(controllers::setup_arm_with_objects_model("kinova_gen3", task.scene)),
      [home](const models::Measurements&, const PortValues&) { return PortValues{{"q_desired", home}}; });
  d.task_model = controllers::setup_placeholder_model();
  d.tracking_controller_template = "SafeController";
  d.tracking_converter_defs = {"q_desired"};
  d.sample = plant.measurements();
  return d;
}

TaskSpec task_with_fraction(double fraction) {
  TaskSpec t = load_task_spec("tasks/pick_and_place.yaml");
  ObligationSettings s;
  s.samples = kSamples;
  s.confidence = kConfidence;
  s.tolerance = fraction;
  t.obligations["safety_feasibility"] = s;
  return t;
}

struct Outcome {
  verify::Obligation ob;
  Recheck recheck;
};

Outcome discharge(const TaskSpec& task) {
  const DesignUnderTest d = safe_design(task);
  CertificationSettings s;
  s.threads = 2;
  s.design_sha256 = "safe design";
  s.task_sha256 = task.sha256;
  CertificationContext c(d, task, s);
  Outcome out;
  out.ob = safety_feasibility_obligation().discharge(c);
  std::cout << "safety_feasibility: " << verify::to_string(out.ob.status) << " in " << out.ob.seconds
            << " s: " << out.ob.message << "\n";
  if (out.ob.status == verify::ObligationStatus::kCertified) {
    AuditOptions audit;
    audit.seed = 11;
    audit.threads = 2;
    out.recheck = safety_feasibility_obligation().recheck(c, out.ob, audit);
  }
  return out;
}

TEST(SafetyFeasibility, BroughtByTheSafeController) {
  const TaskSpec task = task_with_fraction(1.0);
  const std::vector<std::string> req = required_obligations(safe_design(task), task);
  EXPECT_NE(std::find(req.begin(), req.end(), "safety_feasibility"), req.end());
}

TEST(SafetyFeasibility, AThousandthOfTheEffortLimitsLeavesTheSafeSetEmptyAtABoundaryState) {
  const Outcome o = discharge(task_with_fraction(1e-3));
  ASSERT_EQ(o.ob.status, verify::ObligationStatus::kRefuted) << o.ob.message;
  EXPECT_NE(o.ob.message.find("the safe control set is empty at q = ["), std::string::npos) << o.ob.message;
  EXPECT_NE(o.ob.message.find("_link to "), std::string::npos) << o.ob.message;  // the pair
  EXPECT_NE(o.ob.message.find(", active)"), std::string::npos) << o.ob.message;
  ASSERT_TRUE(o.ob.counterexample.has_value());
  EXPECT_GT(o.ob.counterexample->value, 0.0);  // s* > 0: the excess of phi_dot over its bound, m^2/s
  EXPECT_EQ(o.ob.counterexample->initial_state.size(), 15);  // [q; qdot; carrying]
}

TEST(SafetyFeasibility, TheRobotsLimitsAsTheExactLpDecides) {
  const Outcome o = discharge(task_with_fraction(1.0));
  ASSERT_NE(o.ob.status, verify::ObligationStatus::kInconclusive) << o.ob.message;
  const Json& values = o.ob.evidence.at("outcomes").at("values");
  ASSERT_EQ(values.size(), static_cast<std::size_t>(kSamples));
  int feasible = 0;
  for (const Json& v : values) feasible += v.get<double>() <= 0.0;
  std::cout << feasible << " of " << kSamples << " boundary states feasible with the robot's limits\n";
  if (o.ob.status == verify::ObligationStatus::kCertified) {
    EXPECT_EQ(feasible, kSamples);
    EXPECT_TRUE(o.recheck.mismatches.empty()) << o.recheck.mismatches.front();
  } else {
    ASSERT_TRUE(o.ob.counterexample.has_value());
    EXPECT_NE(o.ob.message.find("the safe control set is empty"), std::string::npos) << o.ob.message;
  }
}

}  // namespace
}  // namespace mcv::exec
