// SafeController on the real Gen3 plant in the pick-and-place scene, closed loop at 1 kHz with zero-order hold:
// a reference along the cube's straight line from above the grasp to above the place position drives the plain
// joint PD (its inner law) with the cube through the obstacle, while the safe set algorithm keeps every distance >= d_min in continuous
// time (geometry::SceneCollision's sweep between ticks); the filter is inactive far from obstacles.

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "controllers/safe_controller.h"
#include "geometry/scene_collision.h"
#include "models/ik.h"
#include "models/spatial.h"
#include "models/urdf_loader.h"

namespace mcv::controllers {
namespace {

constexpr double kPeriod = 1e-3;  // s, the task's control period
constexpr double kRamp = 2.0;     // s, the reference's travel time along the path
constexpr int kWaypoints = 20;

struct ClosedLoop {
  std::vector<double> t;
  std::vector<Eigen::VectorXd> q, qdot;
  double max_phi = -INFINITY;
  int projected = 0, infeasible = 0;
};

class SafeControllerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    models::SceneSpec scene;
    scene.add(spec_);
    model_ = setup_arm_with_objects_model("kinova_gen3", scene);
    const models::RobotDescription robot = models::load_urdf(models::urdf_path(models::ArmType::kKinovaGen3));
    auto ik = [&](const Eigen::Vector3d& p, const Eigen::VectorXd& seed) {
      Eigen::Isometry3d X = spec_.pick_pose();
      X.translation() = p;
      models::IkOptions o;
      o.max_iterations = 2000;
      const models::IkResult r = models::solve_ik(robot, "end_effector_link", spec_.carried_object()->tool, X, seed, o);
      EXPECT_TRUE(r.converged);
      return r.q;
    };
    const Eigen::VectorXd home = models::home_configuration(models::ArmType::kKinovaGen3);
    const Eigen::VectorXd above = ik(spec_.pick_pose().translation() + Eigen::Vector3d(0, 0, 0.3), home);
    // The cube's straight line from 5 cm above the grasp to 5 cm above the place position (through the
    // obstacle), by inverse kinematics at kWaypoints points.
    const Eigen::Vector3d a = spec_.pick_pose().translation() + Eigen::Vector3d(0, 0, 0.05);
    const Eigen::Vector3d b = spec_.place_pose().translation() + Eigen::Vector3d(0, 0, 0.05);
    path_.push_back(ik(a, above));
    for (int i = 1; i <= kWaypoints; ++i) path_.push_back(ik(a + (b - a) * i / kWaypoints, path_.back()));
    from_ = path_.front();
  }

  // The closed loop from from_ at rest along path_ for `seconds`, carrying the cube.
  ClosedLoop run(const Controller& c, double seconds) const {
    models::PlantSpec ps = model_.spec;
    ps.options.integrator = models::PlantOptions::Integrator::kExplicitHeun;
    ps.options.fixed_step = kPeriod;
    models::Plant plant(ps);
    plant.set_state(from_, Eigen::VectorXd::Zero(7));
    auto ws = c.make_workspace();
    bool carries = false;
    for (const ResolvedPort& p : c.input_ports()) carries |= p.name == "carrying";
    ClosedLoop r;
    const Eigen::VectorXd state = c.initial_state();
    for (int k = 0; k <= static_cast<int>(seconds / kPeriod); ++k) {
      // A joint-space ramp from from_ to to_ over kRamp seconds, then held.
      const double u = std::min(1.0, plant.time() / kRamp) * kWaypoints;
      const int i = std::min(static_cast<int>(u), kWaypoints - 1);
      const Eigen::VectorXd step = path_[static_cast<std::size_t>(i + 1)] - path_[static_cast<std::size_t>(i)];
      PortValues in = {{"q_desired", path_[static_cast<std::size_t>(i)] + (u - i) * step},
                       {"qdot_desired", (plant.time() < kRamp ? kWaypoints / kRamp : 0.0) * step}};
      if (carries) in["carrying"] = Eigen::VectorXd::Ones(1);
      r.t.push_back(plant.time());
      r.q.push_back(plant.q());
      r.qdot.push_back(plant.qdot());
      const ControllerOutput out = c.compute(plant.measurements(), in, state, ws.get());
      if (const auto it = out.outputs.find("safety_index"); it != out.outputs.end()) {
        r.max_phi = std::max(r.max_phi, it->second[0]);
        r.projected += out.outputs.at("filter_status")[0] == 1.0;
        r.infeasible += out.outputs.at("filter_status")[0] == 2.0;
      }
      plant.advance(out.outputs.at("tau"), plant.time() + kPeriod);
    }
    return r;
  }

  geometry::RunClearance clearance(const ClosedLoop& r) const {
    models::Plant plant(model_.spec);
    const geometry::SceneCollision sc(plant);
    return sc.check_run(plant, r.t, r.q, r.qdot, 0.03,
                        geometry::CarryPhase::kHeld);
  }

  models::PickPlaceSpec spec_;
  ArmModel model_;
  std::vector<Eigen::VectorXd> path_;
  Eigen::VectorXd from_;
};

TEST_F(SafeControllerTest, ThePlainTrackingLawCarriesTheCubeThroughTheObstacle) {
  const JointStiffnessController plain(model_);
  const geometry::RunClearance c = clearance(run(plain, 3.0));
  ASSERT_TRUE(c.violated);
  EXPECT_EQ(c.violation_obstacle, "obstacle");
  EXPECT_LT(c.min_distance, 0.0);  // through it, not only too close
}

TEST_F(SafeControllerTest, TheSafeSetAlgorithmKeepsTheClearanceInContinuousTime) {
  const SafeController safe(model_);
  const auto t0 = std::chrono::steady_clock::now();
  const ClosedLoop r = run(safe, 3.0);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const geometry::RunClearance c = clearance(r);
  EXPECT_FALSE(c.violated) << c.violation_link << " to " << c.violation_obstacle << " at " << c.violation_time
                           << " s: " << c.violation_distance << " m";
  EXPECT_LE(r.max_phi, 0.0);  // from phi <= 0 the run never left the safe set (at the ticks)
  EXPECT_GT(r.projected, 0);  // the filter acted
  EXPECT_EQ(r.infeasible, 0);
  std::printf("safe run: closest %.4f m (%s to %s at %.3f s), max phi %.2e m^2, %d projected ticks, %ld pairs "
              "swept, %ld skipped; %.0f us per tick (controller + plant, wall)\n",
              c.min_distance, c.min_link.c_str(), c.min_obstacle.c_str(), c.min_time, r.max_phi, r.projected,
              c.pairs_swept, c.pairs_skipped, 1e6 * wall / static_cast<double>(r.t.size()));
}

TEST_F(SafeControllerTest, FarFromObstaclesTheNominalTorqueIsPassedOn) {
  const SafeController safe(model_);
  const JointStiffnessController plain(model_);
  models::Plant plant(model_.spec);
  const Eigen::VectorXd home = models::home_configuration(models::ArmType::kKinovaGen3);
  plant.set_state(home, Eigen::VectorXd::Zero(7));
  auto ws = safe.make_workspace();
  auto pws = plain.make_workspace();
  const models::Measurements y = plant.measurements();
  const ControllerOutput a = safe.compute(y, {{"q_desired", home}}, Eigen::VectorXd(), ws.get());
  const ControllerOutput b = plain.compute(y, {{"q_desired", home}}, Eigen::VectorXd(), pws.get());
  EXPECT_EQ(a.outputs.at("filter_status")[0], 0.0);
  EXPECT_LT(a.outputs.at("safety_index")[0], -safe.options().margin);
  EXPECT_LT((a.outputs.at("tau") - b.outputs.at("tau")).norm(), 1e-12);
}

}  // namespace
}  // namespace mcv::controllers
