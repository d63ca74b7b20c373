// The safety_invariance obligation (exec/obligations/safety_invariance.cpp) for the SafeController holding the
// Gen3's home configuration in the pick-and-place scene: runs of the real sampled-data loop (1 kHz, zero-order
// hold, Simbody) from boundary states drawn from the certificate stream; the outcome is what the runs show, a
// certified one is re-derived by the checker, and a refutation names the time, phi and the pair. Brought by the
// SafeController template.

#include <gtest/gtest.h>

#include <iostream>

#include "controllers/safe_controller.h"
#include "exec/obligation.h"
#include "exec/obligations/registry.h"
#include "exec/task_spec.h"

namespace mcv::exec {
namespace {

constexpr int kSamples = 8;           // at confidence 0.75: epsilon = ln(4) / 8 = 0.17
constexpr double kConfidence = 0.75;
constexpr double kHorizon = 0.5;      // s

// The SafeController tracking home (hold_still false) or its measured position (true: the inner law only damps).
DesignUnderTest safe_design(const TaskSpec& task, bool hold_still) {
  models::Plant plant(task.plant_spec());
  task.apply_initial_state(plant);
  const Eigen::VectorXd home = plant.q();
  DesignUnderTest d;
  d.system = std::make_shared<const ControlSystem>(
      nullptr, TaskConverter(),
      std::make_unique<controllers::SafeController>(
          controllers::setup_arm_with_objects_model("kinova_gen3", task.scene)),
      [home, hold_still](const models::Measurements& y, const PortValues&) {
        return PortValues{{"q_desired", hold_still ? y.arm_position : home}};
      });
  d.task_model = controllers::setup_placeholder_model();
  d.tracking_controller_template = "SafeController";
  d.tracking_converter_defs = {"q_desired"};
  d.sample = plant.measurements();
  return d;
}

TaskSpec invariance_task() {
  TaskSpec t = load_task_spec("tasks/pick_and_place.yaml");
  ObligationSettings s;
  s.samples = kSamples;
  s.confidence = kConfidence;
  s.horizon = kHorizon;
  s.tolerance = 0.0;
  t.obligations["safety_invariance"] = s;
  return t;
}

struct Outcome {
  verify::Obligation ob;
  Recheck recheck;
};

Outcome discharge(const TaskSpec& task, bool hold_still) {
  const DesignUnderTest d = safe_design(task, hold_still);
  CertificationSettings s;
  s.threads = 2;
  s.design_sha256 = "safe design";
  s.task_sha256 = task.sha256;
  CertificationContext c(d, task, s);
  Outcome out;
  out.ob = safety_invariance_obligation().discharge(c);
  std::cout << "safety_invariance: " << verify::to_string(out.ob.status) << " in " << out.ob.seconds
            << " s: " << out.ob.message << "\n";
  std::cout << "values (max phi per sample, m^2): " << out.ob.evidence["outcomes"]["values"].dump() << "\n";
  if (out.ob.status == verify::ObligationStatus::kCertified) {
    AuditOptions audit;
    audit.seed = 5;
    audit.threads = 2;
    out.recheck = safety_invariance_obligation().recheck(c, out.ob, audit);
  }
  return out;
}

// Pulled towards home from anywhere in the joint box, the inner joint PD (inertia-scaled gains) saturates the
// torques and spins the wrist past 20 rad/s; the safe set becomes infeasible there (filter_status 2: the nominal
// torque is passed on) and phi leaves it (sample 0: 0.086 m^2 at t = 0.225 s, bracelet_link to obstacle).
TEST(SafetyInvariance, PulledHomeFromAnywhereTheLoopLeavesTheSafeSet) {
  const TaskSpec task = invariance_task();
  const std::vector<std::string> req = required_obligations(safe_design(task, false), task);
  EXPECT_NE(std::find(req.begin(), req.end(), "safety_invariance"), req.end());
  const Outcome o = discharge(task, false);
  ASSERT_EQ(o.ob.status, verify::ObligationStatus::kRefuted) << o.ob.message;
  EXPECT_NE(o.ob.message.find("the loop leaves the safe set: max phi = "), std::string::npos) << o.ob.message;
  EXPECT_NE(o.ob.message.find("_link to "), std::string::npos) << o.ob.message;
  ASSERT_TRUE(o.ob.counterexample.has_value());
  EXPECT_GT(o.ob.counterexample->value, 0.0);
  EXPECT_EQ(o.ob.counterexample->state.size(), 14);
}

// Holding its measured position (the inner law damps the boundary state's motion), as the runs show; a certified
// outcome is re-derived by the checker.
TEST(SafetyInvariance, HoldingStillAsTheRunsShow) {
  const Outcome o = discharge(invariance_task(), true);
  ASSERT_NE(o.ob.status, verify::ObligationStatus::kInconclusive) << o.ob.message;
  if (o.ob.status == verify::ObligationStatus::kCertified) {
    EXPECT_TRUE(o.recheck.mismatches.empty()) << o.recheck.mismatches.front();
    for (const Json& v : o.ob.evidence["outcomes"]["values"]) EXPECT_LE(v.get<double>(), 0.0);
  } else {
    EXPECT_NE(o.ob.message.find("the loop leaves the safe set: max phi = "), std::string::npos) << o.ob.message;
  }
}

}  // namespace
}  // namespace mcv::exec
