// KinematicTrajectoryModelPredictiveController on the real Gen3 plant, the pick-and-place scene and real Ipopt:
// the NLP's gradients against central finite differences, plans from home to the grasp and (carrying the cube)
// from the grasp to the place pose whose knots keep d_min + margin from every obstacle and end at the target, an
// infeasible clearance reported as such with the reference holding the start, and the controller's re-planning
// (first call, target change) with the status on its output.

#include <gtest/gtest.h>

#include <cstdio>

#include "controllers/trajectory_mpc.h"
#include "core/error.h"
#include "geometry/scene_collision.h"
#include "models/spatial.h"

namespace mcv::controllers {
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;

// Central differences with step h on functions whose third derivatives are O(1) (m, rad scales) leave O(h^2)
// truncation and O(eps / h) round-off; FCL's distances are accurate to ~1e-6 (PITFALLS.md), so distance
// derivatives carry ~1e-6 / h of noise: h = 1e-4 gives ~1e-2 there. kGoalTol for the smooth goal terms, kDistTol
// for the distances (the witness points move with q but the distance's derivative is n' J_p exactly).
constexpr double kStep = 1e-4;
constexpr double kGoalTol = 1e-5;
constexpr double kDistTol = 2e-2;

class TrajectoryMpcTest : public ::testing::Test {
 protected:
  void SetUp() override {
    models::SceneSpec scene;
    scene.add(spec_);
    model_ = setup_arm_with_objects_model("kinova_gen3", scene);
    TrajectoryMpcOptions o;
    o.tool_offset = Eigen::Vector3d(0, 0, spec_.grasp_offset);
    mpc_ = std::make_unique<KinematicTrajectoryMpc>(model_, o);
    ws_ = mpc_->make_workspace();
    home_ = models::home_configuration(models::ArmType::kKinovaGen3);
  }

  Vector6d pose(const Eigen::Isometry3d& X) const { return models::pose_from_transform(X); }

  // The smallest distance over the plan's knots 1..N of the world the plan was made in, m.
  double min_knot_distance(const Plan& p, bool carrying) const {
    models::Plant plant(model_.spec);
    const geometry::SceneCollision sc(plant);
    const auto& w = sc.world(carrying ? geometry::CarryPhase::kHeld : geometry::CarryPhase::kResting);
    double d = INFINITY;
    for (int k = 1; k < p.knots.rows(); ++k) {
      plant.set_q(p.knots.row(k).transpose());
      d = std::min(d, w.closest(w.link_poses(plant)).distance);
    }
    return d;
  }

  // Distance of the controlled frame at the plan's last knot from the target, m and rad.
  std::pair<double, double> final_error(const Plan& p, const Eigen::Isometry3d& target) const {
    models::Plant plant(model_.spec);
    plant.set_q(p.knots.bottomRows(1).transpose());
    const Eigen::Isometry3d X = models::transform_from_pose(plant.ee_pose()) *
                                Eigen::Translation3d(0, 0, spec_.grasp_offset);
    return {(X.translation() - target.translation()).norm(),
            Eigen::AngleAxisd(target.linear().transpose() * X.linear()).angle()};
  }

  models::PickPlaceSpec spec_;
  ArmModel model_;
  std::unique_ptr<KinematicTrajectoryMpc> mpc_;
  std::unique_ptr<ControllerWorkspace> ws_;
  Eigen::VectorXd home_;
};

TEST_F(TrajectoryMpcTest, ExactGradientsMatchFiniteDifferences) {
  const int N = mpc_->options().num_steps, n = mpc_->n_arm();
  Eigen::VectorXd x(N * n);
  for (int k = 0; k < N; ++k)  // a path from home bending towards the obstacle
    x.segment(k * n, n) = home_ + (k + 1.0) / N * (Eigen::VectorXd(7) << 0.9, 0.6, 0, 0.4, 0, 0.3, 0).finished();
  const Vector6d target = pose(spec_.pick_pose());
  for (bool carrying : {false, true}) {
    const auto v = mpc_->evaluate_nlp(home_, target, carrying, x, ws_.get());
    const int steps = N * n;
    for (int j = 0; j < x.size(); j += 3) {
      Eigen::VectorXd xp = x, xm = x;
      xp[j] += kStep;
      xm[j] -= kStep;
      const auto vp = mpc_->evaluate_nlp(home_, target, carrying, xp, ws_.get());
      const auto vm = mpc_->evaluate_nlp(home_, target, carrying, xm, ws_.get());
      EXPECT_NEAR(v.gradient[j], (vp.f - vm.f) / (2 * kStep), kGoalTol * std::max(1.0, std::abs(v.gradient[j])))
          << "objective, x[" << j << "]";
      const Eigen::VectorXd fd = (vp.g - vm.g) / (2 * kStep);
      for (int r = 0; r < steps; ++r) EXPECT_NEAR(v.jacobian(r, j), fd[r], 1e-9) << "step row " << r;
      for (int r = steps; r < v.g.size(); ++r)
        EXPECT_NEAR(v.jacobian(r, j), fd[r], kDistTol) << "distance row " << r << ", x[" << j << "]";
    }
  }
}

TEST_F(TrajectoryMpcTest, PlansFromHomeToTheGraspAndAroundTheObstacleToThePlace) {
  // Home to the top-down grasp turns the wrist further than one 3 s plan at half the velocity limits allows:
  // the first plan gets close, the next one (from where the first ends, as after resolve_period) arrives.
  const Plan first = mpc_->solve(home_, pose(spec_.pick_pose()), false, Eigen::MatrixXd(), ws_.get());
  ASSERT_EQ(first.status, PlanStatus::kSolved) << to_string(first.status);
  const double clear = mpc_->options().min_distance + mpc_->options().margin;
  EXPECT_GE(min_knot_distance(first, false), clear - 1e-5);
  EXPECT_LT(final_error(first, spec_.pick_pose()).first, 0.05);
  const Plan to_pick = mpc_->solve(first.knots.bottomRows(1).transpose(), pose(spec_.pick_pose()), false,
                                   Eigen::MatrixXd(), ws_.get());
  ASSERT_EQ(to_pick.status, PlanStatus::kSolved) << to_string(to_pick.status);
  EXPECT_GE(min_knot_distance(to_pick, false), clear - 1e-5);
  auto [dp, da] = final_error(to_pick, spec_.pick_pose());
  EXPECT_LT(dp, 1e-3);
  EXPECT_LT(da, 1e-2);
  const Eigen::VectorXd at_pick = to_pick.knots.bottomRows(1).transpose();
  const Plan to_place = mpc_->solve(at_pick, pose(spec_.place_pose()), true, Eigen::MatrixXd(), ws_.get());
  ASSERT_EQ(to_place.status, PlanStatus::kSolved) << to_string(to_place.status);
  EXPECT_GE(min_knot_distance(to_place, true), clear - 1e-5);
  std::tie(dp, da) = final_error(to_place, spec_.place_pose());
  EXPECT_LT(dp, 1e-3);
  EXPECT_LT(da, 1e-2);
  std::printf("MPC solves: home %.1f ms (%d iterations), to pick %.1f ms (%d), to place %.1f ms (%d)\n",
              1e3 * first.solve_seconds, first.iterations, 1e3 * to_pick.solve_seconds, to_pick.iterations,
              1e3 * to_place.solve_seconds, to_place.iterations);
}

TEST_F(TrajectoryMpcTest, AnUnreachableClearanceIsInfeasibleAndHoldsTheStart) {
  TrajectoryMpcOptions o = mpc_->options();
  o.min_distance = 0.6;  // no configuration keeps every link 0.6 m from the table
  const KinematicTrajectoryMpc mpc(model_, o);
  auto ws = mpc.make_workspace();
  const Plan p = mpc.solve(home_, pose(spec_.pick_pose()), false, Eigen::MatrixXd(), ws.get());
  EXPECT_NE(p.status, PlanStatus::kSolved);
  models::Measurements y;
  y.time = 0.0;
  y.arm_position = home_;
  y.arm_velocity = Eigen::VectorXd::Zero(7);
  const ControllerOutput out = mpc.compute(y, {{"target_pose", pose(spec_.pick_pose())}}, mpc.initial_state(), ws.get());
  EXPECT_NE(out.outputs.at("solve_status")[0], 0.0);
  EXPECT_LT((out.outputs.at("q_desired") - home_).norm(), 1e-12);
  EXPECT_LT(out.outputs.at("qdot_desired").norm(), 1e-12);
}

TEST_F(TrajectoryMpcTest, ReplansOnItsFirstCallAndWhenTheTargetChanges) {
  models::Measurements y;
  y.time = 0.0;
  y.arm_position = home_;
  y.arm_velocity = Eigen::VectorXd::Zero(7);
  const PortValues to_pick = {{"target_pose", pose(spec_.pick_pose())}};
  ControllerOutput a = mpc_->compute(y, to_pick, mpc_->initial_state(), ws_.get());
  EXPECT_EQ(a.outputs.at("solve_status")[0], 0.0);
  EXPECT_LT((a.outputs.at("q_desired") - home_).norm(), 1e-12);  // the plan starts where the arm is
  EXPECT_EQ(a.next_state[0], 0.0);                                // planned at t = 0
  y.time = 1.0;
  const ControllerOutput b = mpc_->compute(y, to_pick, a.next_state, ws_.get());
  EXPECT_EQ(b.next_state[0], 0.0);  // no re-plan within the resolve period
  EXPECT_GT(b.outputs.at("qdot_desired").norm(), 0.0);
  y.arm_position = b.outputs.at("q_desired");
  const ControllerOutput c =
      mpc_->compute(y, {{"target_pose", pose(spec_.place_pose())}, {"carrying", Eigen::VectorXd::Ones(1)}},
                    b.next_state, ws_.get());
  EXPECT_EQ(c.next_state[0], 1.0);  // re-planned for the new target
  EXPECT_EQ(c.outputs.at("solve_status")[0], 0.0);
  EXPECT_LT((c.outputs.at("q_desired") - y.arm_position).norm(), 1e-9);  // from the reference the arm tracked
}

}  // namespace
}  // namespace mcv::controllers
