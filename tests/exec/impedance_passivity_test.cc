// impedance_passivity on the open-door task's plant: a CartesianStiffnessController with the documented
// sampled-data-safe gains is certified; an over-damped rotational impedance, stable in continuous time, is refuted
// by the sampled-data bound at 1 kHz; a stiffness that is not positive definite is refuted; the checker's
// recheck agrees with the evidence.

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <iostream>

#include "controllers/arm_controllers.h"
#include "exec/obligation.h"
#include "exec/task_spec.h"

namespace mcv::exec {
namespace {

DesignUnderTest stiffness_design(const TaskSpec& task, const controllers::CartesianStiffnessGains& gains) {
  const controllers::ArmModel model = controllers::setup_arm_model("kinova_gen3");
  models::Plant plant(task.plant_spec());
  task.apply_initial_state(plant);
  const models::Vector6d start = plant.ee_pose();
  DesignUnderTest d;
  d.system = std::make_shared<const ControlSystem>(
      nullptr, TaskConverter(), std::make_unique<controllers::CartesianStiffnessController>(model, gains),
      [start](const models::Measurements&, const PortValues&) { return PortValues{{"target_pose", start}}; });
  d.task_model = controllers::setup_placeholder_model();
  d.tracking_controller_template = "CartesianStiffnessController";
  d.tracking_converter_defs = {"target_pose"};
  d.sample = plant.measurements();
  return d;
}

verify::Obligation discharge(const TaskSpec& task, const controllers::CartesianStiffnessGains& gains) {
  const DesignUnderTest d = stiffness_design(task, gains);
  CertificationSettings s;
  s.threads = 1;
  CertificationContext c(d, task, s);
  const ObligationProcedure* o = find_obligation("impedance_passivity");
  EXPECT_NE(o, nullptr);
  verify::Obligation ob = o->discharge(c);
  std::cout << "impedance_passivity: " << verify::to_string(ob.status) << ": " << ob.message << "\n";
  if (ob.status == verify::ObligationStatus::kCertified) {
    const Recheck r = o->recheck(c, ob, AuditOptions{});
    EXPECT_TRUE(r.mismatches.empty()) << (r.mismatches.empty() ? "" : r.mismatches[0]);
  }
  return ob;
}

TEST(ImpedancePassivity, RequiredByCartesianStiffness) {
  const TaskSpec task = load_task_spec("tasks/open_door.yaml");
  const DesignUnderTest d = stiffness_design(task, {});
  const std::vector<std::string> req = required_obligations(d, task);
  EXPECT_NE(std::find(req.begin(), req.end(), "impedance_passivity"), req.end());
}

TEST(ImpedancePassivity, DefaultGainsAreCertified) {
  const TaskSpec task = load_task_spec("tasks/open_door.yaml");
  const verify::Obligation ob = discharge(task, {});
  EXPECT_EQ(ob.status, verify::ObligationStatus::kCertified) << ob.message;
  EXPECT_LT(ob.evidence["spectral_radius"].get<double>(), 1.0);
}

TEST(ImpedancePassivity, OverDampedDiscreteImpedanceIsRefutedThoughStableInContinuousTime) {
  const TaskSpec task = load_task_spec("tasks/open_door.yaml");
  controllers::CartesianStiffnessGains g;
  g.cartesian_damping << 3.0, 3.0, 3.0, 40, 40, 40;  // N m s/rad on the wrist's ~1e-3 kg m^2: d T / m >> 2
  // The continuous-time impedance Lambda^-1 (-K x - D v) is stable for any positive K, D (a passive mechanical
  // impedance): eigenvalues of [[0, I], [-G K, -G D]] in the open left half plane.
  models::Plant plant(task.plant_spec());
  task.apply_initial_state(plant);
  const Eigen::MatrixXd J = plant.ee_jacobian();
  const Eigen::MatrixXd G = J * plant.mass_matrix().llt().solve(J.transpose());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(12, 12);
  A.topRightCorner(6, 6).setIdentity();
  A.bottomLeftCorner(6, 6) = -G * g.cartesian_stiffness.asDiagonal();
  A.bottomRightCorner(6, 6) = -G * g.cartesian_damping.asDiagonal();
  EXPECT_LT(A.eigenvalues().real().maxCoeff(), 0.0);
  const verify::Obligation ob = discharge(task, g);
  EXPECT_EQ(ob.status, verify::ObligationStatus::kRefuted) << ob.message;
  EXPECT_GT(ob.evidence["spectral_radius"].get<double>(), 1.0);
  EXPECT_NE(ob.message.find("over-damped for the sampling period"), std::string::npos) << ob.message;
  ASSERT_TRUE(ob.counterexample.has_value());
}

TEST(ImpedancePassivity, StiffnessNotPositiveDefiniteIsRefuted) {
  const TaskSpec task = load_task_spec("tasks/open_door.yaml");
  controllers::CartesianStiffnessGains g;
  g.cartesian_stiffness[4] = 0.0;
  const verify::Obligation ob = discharge(task, g);
  EXPECT_EQ(ob.status, verify::ObligationStatus::kRefuted) << ob.message;
  EXPECT_NE(ob.message.find("stiffness is not positive definite"), std::string::npos) << ob.message;
}

}  // namespace
}  // namespace mcv::exec
