// The safe pick-and-place task (issue 10): tasks/pick_and_place.yaml loads into a pick_and_place scene whose
// obstacles and carried cube reach the collision geometry; bad scene input names the field (a box with a
// negative size, point clouds without volume, an obstacle overlapping the arm's start); the pick_and_place
// success kind on kinematic runs of the real Gen3 plant: a run over the obstacle picks, places and stays clear, a
// jump through the obstacle between two clear ticks is caught between the ticks, and a run that never reaches the
// grasp fails "picked".

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "exec/control_system.h"
#include "exec/success.h"
#include "exec/task_spec.h"
#include "geometry/scene_collision.h"
#include "models/ik.h"
#include "models/urdf_loader.h"

namespace mcv::exec {
namespace {

const char* kTask = "tasks/pick_and_place.yaml";

std::string task_text() {
  std::ifstream in(kTask);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// The task file with `from` replaced by `to`, loaded from a temporary file; returns the error message ("" if it
// loaded).
std::string load_error(const std::string& from, const std::string& to) {
  std::string text = task_text();
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  const std::string path = (std::filesystem::temp_directory_path() / "mcv_pick_place_bad.yaml").string();
  std::ofstream(path) << text;
  try {
    load_task_spec(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(PickPlaceTask, FileLoadsIntoTheSceneWithItsObstaclesAndCube) {
  const TaskSpec t = load_task_spec(kTask);
  const auto* s = t.scene.find<models::PickPlaceSpec>();
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(t.success_kind, "pick_and_place");
  EXPECT_DOUBLE_EQ(t.pick_and_place.clearance, 0.03);
  const std::vector<models::SceneObstacle> obstacles = s->collision_obstacles();
  ASSERT_EQ(obstacles.size(), 3u);
  EXPECT_EQ(obstacles[2].name, "obstacle");
  EXPECT_NEAR(obstacles[2].center.z(), 0.101, 1e-12);  // the original scene's obstacle centre
  EXPECT_NEAR(obstacles[1].center.z(), 0.026, 1e-12);  // and goal box centre
  // The straight cube path from pick to place passes through the obstacle box (the task's premise).
  const Eigen::Vector3d a = s->pick_pose().translation(), b = s->place_pose().translation();
  bool inside = false;
  for (double u = 0.0; u <= 1.0; u += 1e-3) {
    const Eigen::Vector3d p = a + u * (b - a);
    inside |= ((p - obstacles[2].center).cwiseAbs().array() < obstacles[2].size.array() / 2).all();
  }
  EXPECT_TRUE(inside);
  models::Plant plant(t.plant_spec());
  t.apply_initial_state(plant);
  const geometry::SceneCollision sc(plant);
  EXPECT_TRUE(sc.carries());
  // The arm at home is clear of every obstacle by more than d_min.
  const auto& w = sc.world(geometry::CarryPhase::kResting);
  EXPECT_GT(w.closest(w.link_poses(plant)).distance, 0.03);
}

TEST(PickPlaceTask, BadSceneInputNamesTheField) {
  std::string e = load_error("obstacle_width: 0.1", "obstacle_width: -0.1");
  EXPECT_NE(e.find("scene.pick_and_place.obstacle_width"), std::string::npos) << e;
  EXPECT_NE(e.find("expected a number in (0"), std::string::npos) << e;
  e = load_error("    grasp_offset: 0.14", "    obstacle_clouds:\n      - [[0.3, -0.3, 0], [0.35, -0.3, 0], [0.3, -0.25, 0.1]]\n    grasp_offset: 0.14");
  EXPECT_NE(e.find("scene.pick_and_place.obstacle_clouds[0]"), std::string::npos) << e;
  EXPECT_NE(e.find("at least 4 affinely independent points, found 3"), std::string::npos) << e;
  e = load_error("    grasp_offset: 0.14",
                 "    obstacle_clouds:\n      - [[0.3, -0.3, 0], [0.35, -0.3, 0], [0.3, -0.25, 0.1], [0.35, -0.25, 0.1], "
                 "[0.3, -0.2, 0.1]]\n      - [[0.3, -0.3, 0], [0.35, -0.3, 0], [0.3, -0.25, 0], [0.4, -0.4, 0]]\n"
                 "    grasp_offset: 0.14");
  EXPECT_NE(e.find("scene.pick_and_place.obstacle_clouds[1]"), std::string::npos) << e;
  EXPECT_NE(e.find("one plane"), std::string::npos) << e;
  // An obstacle where the arm's wrist is at home (the bare end effector is near (0.457, 0, 0.434)).
  e = load_error("obstacle_y: 0.3", "obstacle_y: 0.0");
  EXPECT_EQ(e, "");  // 0.202 m high: below the wrist
  std::string text = task_text();
  e = load_error("obstacle_height: 0.202\n", "obstacle_height: 0.6\n");
  EXPECT_EQ(e, "");  // 0.6 m high but at y = 0.3: beside the arm
  text.replace(text.find("obstacle_y: 0.3"), 15, "obstacle_y: 0.0");
  text.replace(text.find("obstacle_height: 0.202"), 22, "obstacle_height: 0.6");
  text.replace(text.find("obstacle_x: 0.4"), 15, "obstacle_x: 0.45");
  const std::string path = (std::filesystem::temp_directory_path() / "mcv_pick_place_overlap.yaml").string();
  std::ofstream(path) << text;
  try {
    load_task_spec(path);
    ADD_FAILURE() << "accepted an obstacle through the arm";
  } catch (const InputError& err) {
    const std::string m = err.what();
    EXPECT_NE(m.find("field \"scene.pick_and_place.obstacle_x\""), std::string::npos) << m;
    EXPECT_NE(m.find("overlaps the arm at its start configuration"), std::string::npos) << m;
  }
  // A valid cloud is another obstacle.
  e = load_error("    grasp_offset: 0.14",
                 "    obstacle_clouds:\n      - [[0.3, -0.3, 0], [0.35, -0.3, 0], [0.3, -0.25, 0], [0.3, -0.3, 0.1]]\n"
                 "    grasp_offset: 0.14");
  EXPECT_EQ(e, "");
}

// Kinematic runs on the real plant: joint configurations by inverse kinematics of the gripper frame.
class PickPlaceRuns : public ::testing::Test {
 protected:
  void SetUp() override {
    task_ = load_task_spec(kTask);
    scene_ = task_.scene.find<models::PickPlaceSpec>();
    robot_ = models::load_urdf(models::urdf_path(task_.robot));
    home_ = models::home_configuration(task_.robot);
  }

  Eigen::VectorXd ik(const Eigen::Vector3d& p, const Eigen::VectorXd& seed) const {
    Eigen::Isometry3d X = scene_->pick_pose();
    X.translation() = p;
    models::IkOptions options;
    options.max_iterations = 2000;
    const models::IkResult r =
        models::solve_ik(robot_, "end_effector_link", scene_->carried_object()->tool, X, seed, options);
    EXPECT_TRUE(r.converged) << p.transpose();
    return r.q;
  }

  // Joint-space straight segments between configurations, `ticks` each, smooth (cosine) timing, then `rest`
  // ticks at rest at every configuration.
  Trajectory run_through(const std::vector<Eigen::VectorXd>& qs, int ticks, int rest) const {
    Trajectory tr;
    tr.control_period = task_.control_period();
    tr.n_arm = 7;
    const double T = tr.control_period;
    double t = 0.0;
    auto push = [&](const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
      TrajectorySample s;
      s.time = static_cast<double>(tr.samples.size()) * T;
      s.q = q;
      s.qdot = qd;
      s.tau = Eigen::VectorXd::Zero(7);
      tr.samples.push_back(s);
      t += T;
    };
    for (std::size_t i = 0; i + 1 < qs.size(); ++i) {
      for (int k = 0; k < rest; ++k) push(qs[i], Eigen::VectorXd::Zero(7));
      const double D = ticks * T;
      for (int k = 0; k < ticks; ++k) {
        const double u = 0.5 - 0.5 * std::cos(M_PI * k / ticks);
        const double du = 0.5 * M_PI / D * std::sin(M_PI * k / ticks);
        push(qs[i] + u * (qs[i + 1] - qs[i]), du * (qs[i + 1] - qs[i]));
      }
    }
    for (int k = 0; k < rest; ++k) push(qs.back(), Eigen::VectorXd::Zero(7));
    while (tr.samples.size() < static_cast<std::size_t>(std::lround(task_.duration / T))) push(qs.back(), Eigen::VectorXd::Zero(7));  // the task's whole run
    return tr;
  }

  TaskSpec task_;
  const models::PickPlaceSpec* scene_ = nullptr;
  models::RobotDescription robot_;
  Eigen::VectorXd home_;
};

TEST_F(PickPlaceRuns, ARunOverTheObstacleIsPickedPlacedAndClear) {
  const Eigen::Vector3d pick = scene_->pick_pose().translation(), place = scene_->place_pose().translation();
  const Eigen::VectorXd q_above_pick = ik(pick + Eigen::Vector3d(0, 0, 0.3), home_);
  const Eigen::VectorXd q_pick = ik(pick, q_above_pick);
  const Eigen::VectorXd q_above_place = ik(place + Eigen::Vector3d(0, 0, 0.3), q_above_pick);
  const Eigen::VectorXd q_place = ik(place, q_above_place);
  const Trajectory tr = run_through({home_, q_above_pick, q_pick, q_above_pick, q_above_place, q_place}, 1500, 20);
  const auto t0 = std::chrono::steady_clock::now();
  const SuccessReport r = evaluate_pick_and_place(tr, task_.pick_and_place, task_.plant_spec());
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.status, SuccessStatus::kSucceeded) << r.summary();
  std::printf("clearance check: %.1f us per tick over %zu ticks (distances, phases, sweeps where needed)\n",
              1e6 * wall / static_cast<double>(tr.samples.size()), tr.samples.size());
}

TEST_F(PickPlaceRuns, AJumpThroughTheObstacleBetweenTwoClearTicksIsCaughtBetweenThem) {
  const Eigen::Vector3d pick = scene_->pick_pose().translation(), place = scene_->place_pose().translation();
  const Eigen::VectorXd q_above_pick = ik(pick + Eigen::Vector3d(0, 0, 0.3), home_);
  const Eigen::VectorXd q_pick = ik(pick, q_above_pick);
  // Lifted 5 cm, then in one tick to 5 cm above the place pose: the cube's straight path crosses the obstacle.
  const Eigen::VectorXd q_lift = ik(pick + Eigen::Vector3d(0, 0, 0.05), q_pick);
  const Eigen::VectorXd q_over = ik(place + Eigen::Vector3d(0, 0, 0.05), q_lift);
  Trajectory tr = run_through({home_, q_above_pick, q_pick, q_lift}, 1500, 20);
  // Cut at the last rest tick at q_lift, then one tick later at q_over, at rest there.
  while (tr.samples.back().time > 4.6) tr.samples.pop_back();
  for (int k = 0; k < 20; ++k) {
    TrajectorySample s = tr.samples.back();
    s.time += tr.control_period;
    s.q = q_over;
    tr.samples.push_back(s);
  }
  models::Plant plant(task_.plant_spec());
  const geometry::SceneCollision sc(plant);
  std::vector<double> times;
  std::vector<Eigen::VectorXd> q, qd;
  for (const TrajectorySample& s : tr.samples) {
    times.push_back(s.time);
    q.push_back(s.q);
    qd.push_back(s.qdot);
  }
  const geometry::RunClearance c = sc.check_run(plant, times, q, qd, 0.03);
  EXPECT_FALSE(std::isnan(c.pick_time));
  EXPECT_GT(c.min_distance, 0.03) << "every tick is clear: " << c.min_link << " " << c.min_obstacle;
  ASSERT_TRUE(c.violated);
  EXPECT_TRUE(c.between_ticks);
  EXPECT_EQ(c.violation_obstacle, "obstacle");
  EXPECT_GT(c.violation_time, times[times.size() - 21]);
  EXPECT_LT(c.violation_time, times[times.size() - 20]);
  const SuccessReport r = evaluate_pick_and_place(tr, task_.pick_and_place, task_.plant_spec());
  EXPECT_EQ(r.status, SuccessStatus::kFailed);
}

TEST_F(PickPlaceRuns, ARunThatNeverReachesTheGraspIsNotPicked) {
  const Eigen::Vector3d pick = scene_->pick_pose().translation();
  const Eigen::VectorXd q_near = ik(pick + Eigen::Vector3d(0, 0, 0.02), home_);  // 2 cm above: outside 1 cm
  const Trajectory tr = run_through({home_, q_near}, 1500, 50);
  const SuccessReport r = evaluate_pick_and_place(tr, task_.pick_and_place, task_.plant_spec());
  EXPECT_EQ(r.status, SuccessStatus::kFailed);
  ASSERT_GE(r.checks.size(), 2u);
  EXPECT_EQ(r.checks[1].name, "picked");
  EXPECT_FALSE(r.checks[1].passed);
}

// The control system's grasp sensor (measured_grasp) follows the same attach rule, tick by tick, as the clearance
// check's carry phase: the run over the obstacle picks at the same tick and places at the same tick.
TEST_F(PickPlaceRuns, TheGraspSensorPicksAndPlacesAtTheTicksTheClearanceCheckDoes) {
  const Eigen::Vector3d pick = scene_->pick_pose().translation(), place = scene_->place_pose().translation();
  const Eigen::VectorXd q_above_pick = ik(pick + Eigen::Vector3d(0, 0, 0.3), home_);
  const Eigen::VectorXd q_pick = ik(pick, q_above_pick);
  const Eigen::VectorXd q_above_place = ik(place + Eigen::Vector3d(0, 0, 0.3), q_above_pick);
  const Eigen::VectorXd q_place = ik(place, q_above_place);
  const Trajectory tr = run_through({home_, q_above_pick, q_pick, q_above_pick, q_above_place, q_place}, 1500, 20);
  models::Plant plant(task_.plant_spec());
  const models::CarriedObject cube = *scene_->carried_object();
  int phase = 0;
  double held_at = NAN, placed_at = NAN;
  for (const TrajectorySample& s : tr.samples) {
    plant.set_time(s.time);
    plant.set_state(s.q, s.qdot);
    const int next = next_grasp_phase(cube, plant.measurements(), phase);
    if (next == 1 && phase == 0) held_at = s.time;
    if (next == 2 && phase == 1) placed_at = s.time;
    phase = next;
  }
  const geometry::SceneCollision sc(plant);
  std::vector<double> times;
  std::vector<Eigen::VectorXd> q, qd;
  for (const TrajectorySample& s : tr.samples) {
    times.push_back(s.time);
    q.push_back(s.q);
    qd.push_back(s.qdot);
  }
  const geometry::RunClearance c = sc.check_run(plant, times, q, qd, 0.03);
  ASSERT_FALSE(std::isnan(c.pick_time));
  ASSERT_FALSE(std::isnan(c.place_time));
  EXPECT_EQ(held_at, c.pick_time);
  EXPECT_EQ(placed_at, c.place_time);
  EXPECT_EQ(phase, 2);
}

}  // namespace
}  // namespace mcv::exec
