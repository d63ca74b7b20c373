// The collision geometry of issue 10 against hand-computed values: capsule-box distances and witness points,
// signed overlap, CGAL hulls of point clouds equal to the box they sample, joint-space distance gradients against
// finite differences on the real Gen3 and Panda plants, and continuous checks that catch a pass-through between
// two ticks whose end poses are both clear.

#include <gtest/gtest.h>

#include <random>
#include <set>

#include "core/error.h"
#include "geometry/collision_world.h"
#include "models/spatial.h"

namespace mcv::geometry {
namespace {

using V = Eigen::Vector3d;

// FCL's separated distances are accurate to ~1.5e-6 at our tolerance (PITFALLS.md); EPA's overlap depth to ~1e-6.
constexpr double kDistanceTol = 1e-5;

Capsule bar(double z, double r) { return Capsule{"world", "bar", V(-0.2, 0, z), V(0.2, 0, z), r}; }

std::vector<Eigen::Isometry3d> at_origin(std::size_t n) { return std::vector<Eigen::Isometry3d>(n, Eigen::Isometry3d::Identity()); }

TEST(Collision, CapsuleAboveABoxHasTheHandComputedDistanceWitnessesAndNormal) {
  const CollisionWorld w({bar(0.7, 0.05)}, {box_obstacle("box", V(0, 0, 0), V(1, 1, 1))});
  const PairDistance d = w.closest(at_origin(1));
  EXPECT_NEAR(d.distance, 0.7 - 0.5 - 0.05, kDistanceTol);  // bar height - box top - radius
  EXPECT_NEAR(d.on_capsule.z(), 0.65, kDistanceTol);
  EXPECT_NEAR(d.on_obstacle.z(), 0.5, kDistanceTol);
  EXPECT_LT((d.normal - V(0, 0, 1)).norm(), 1e-6);
}

TEST(Collision, OverlapIsANegativeDistanceWhoseNormalPointsOut) {
  const CollisionWorld w({bar(0.52, 0.05)}, {box_obstacle("box", V(0, 0, 0), V(1, 1, 1))});
  const PairDistance d = w.closest(at_origin(1));
  EXPECT_NEAR(d.distance, 0.52 - 0.05 - 0.5, kDistanceTol);  // 3 cm deep
  EXPECT_GT(d.normal.z(), 0.999);  // moving the capsule up reduces the overlap
}

TEST(Collision, HullOfAPointCloudOfACubeIsThatCube) {
  std::vector<V> points;
  for (int i = 0; i < 8; ++i) points.emplace_back(i & 1 ? 0.5 : -0.5, i & 2 ? 0.5 : -0.5, i & 4 ? 0.5 : -0.5);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.49, 0.49);
  for (int i = 0; i < 300; ++i) points.emplace_back(u(rng), u(rng), u(rng));
  const Obstacle cloud = point_cloud_obstacle("cloud", points);
  ASSERT_EQ(cloud.hull.vertices.size(), 8u);
  ASSERT_EQ(cloud.hull.triangles.size(), 12u);
  for (const auto& t : cloud.hull.triangles) {  // counter-clockwise from outside: the normal points away from 0
    const V a = cloud.hull.vertices[t[0]], b = cloud.hull.vertices[t[1]], c = cloud.hull.vertices[t[2]];
    EXPECT_GT((b - a).cross(c - a).dot((a + b + c) / 3.0), 0.0);
  }
  for (double z : {0.7, 0.9, 0.52}) {
    const CollisionWorld as_box({bar(z, 0.05)}, {box_obstacle("box", V(0, 0, 0), V(1, 1, 1))});
    const CollisionWorld as_cloud({bar(z, 0.05)}, {cloud});
    EXPECT_NEAR(as_cloud.closest(at_origin(1)).distance, as_box.closest(at_origin(1)).distance, kDistanceTol) << z;
  }
}

TEST(Collision, DegenerateCloudsAreInputErrorsNamingTheObstacle) {
  const std::vector<V> flat = {V(0, 0, 0), V(1, 0, 0), V(0, 1, 0), V(1, 1, 0), V(0.5, 0.5, 0)};
  for (const auto& pts : {flat, std::vector<V>{V(0, 0, 0), V(1, 0, 0), V(0, 1, 0)}}) {
    try {
      point_cloud_obstacle("scene.obstacles[1].points", pts);
      ADD_FAILURE() << "accepted a cloud without volume";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("scene.obstacles[1].points"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(box_obstacle("box", V(0, 0, 0), V(0.1, -0.1, 0.1)), InputError);
}

// A pass-through between two ticks: clear at both ends, through the wall in between.
TEST(Collision, SweepCatchesAPassThroughThatBothTicksMiss) {
  const CollisionWorld w({Capsule{"world", "ball", V(0, 0, 0), V(0, 0, 0), 0.02}},
                         {box_obstacle("wall", V(0, 0, 0), V(0.01, 1, 1))});
  Eigen::Isometry3d a = Eigen::Isometry3d::Identity(), b = a;
  a.translation() = V(-0.1, 0, 0);
  b.translation() = V(0.1, 0, 0);
  ASSERT_GT(w.closest({a}).distance, 0.05);
  ASSERT_GT(w.closest({b}).distance, 0.05);
  const SweepHit hit = w.sweep({a}, {b}, 0.03);
  ASSERT_TRUE(hit.hit);
  // First violation of the 3 cm clearance: the ball's centre at x = -(0.005 + 0.02 + 0.03), 45 % of the way.
  EXPECT_NEAR(hit.fraction, (0.1 - 0.055) / 0.2, 1e-3);
  Eigen::Isometry3d beside_a = a, beside_b = b;
  beside_a.translation().y() = beside_b.translation().y() = 0.6;
  EXPECT_FALSE(w.sweep({beside_a}, {beside_b}, 0.03).hit);
}

models::PlantSpec arm_spec(models::ArmType arm) {
  models::PlantSpec s;
  s.arm = arm;
  return s;
}

TEST(Collision, EveryCapsuleRidesOnABodyOfTheArmsPlant) {
  for (const models::ArmType arm : {models::ArmType::kKinovaGen3, models::ArmType::kFrankaPanda}) {
    const models::Plant plant(arm_spec(arm));
    const std::vector<std::string> names = plant.body_names();
    const std::set<std::string> bodies(names.begin(), names.end());
    for (const Capsule& c : arm_capsules(arm)) EXPECT_TRUE(bodies.count(c.link)) << c.link;
  }
  for (const Capsule& c : arm_capsules(models::ArmType::kFrankaPanda)) EXPECT_GE(c.radius, 0.02 + kPandaSafetyDistance);
}

// dd/dq = n' J_p against central differences of the same pair's distance. Step 1e-5 rad: FCL's distance error
// (~1e-9 here) over the step is ~1e-4, the truncation error ~1e-10; the tolerance 1e-3 covers both. The arm is
// moved off its reference pose by a seeded offset: at the Panda's "ready" pose link6's capsule lies parallel to
// the goal box's face, its closest points are not unique, and d is not differentiable there (the facts file's
// feature switch), which a central difference averages over.
TEST(Collision, DistanceGradientMatchesFiniteDifferencesOnTheRealArms) {
  for (const models::ArmType arm : {models::ArmType::kKinovaGen3, models::ArmType::kFrankaPanda}) {
    models::Plant plant(arm_spec(arm));
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> offset(-0.15, 0.15);
    Eigen::VectorXd q = models::home_configuration(arm);
    for (int i = 0; i < q.size(); ++i) q[i] += offset(rng);
    plant.set_q(q);
    // The original scene's obstacle box near (0.4, 0.3, 0.101), and one under the end effector.
    const CollisionWorld w(arm_capsules(arm), {box_obstacle("obstacle", V(0.4, 0.3, 0.101), V(0.1, 0.1, 0.2)),
                                               box_obstacle("goal", V(0.55, 0, 0.026), V(0.1, 0.1, 0.05))});
    const Eigen::VectorXd q0 = plant.q();
    for (const PairDistance& d : w.distances(w.link_poses(plant))) {
      if (d.capsule < 2) continue;  // the base capsules do not move with the first joints
      const Eigen::RowVectorXd g = w.gradient(plant, d);
      for (int i = 0; i < plant.n_arm(); ++i) {
        auto dist_at = [&](double h) {
          Eigen::VectorXd q = q0;
          q[i] += h;
          plant.set_q(q);
          return w.distances(w.link_poses(plant))[static_cast<std::size_t>(d.capsule * 2 + d.obstacle)].distance;
        };
        const double fd = (dist_at(1e-5) - dist_at(-1e-5)) / 2e-5;
        plant.set_q(q0);
        EXPECT_NEAR(g[i], fd, 1e-3 * std::max(1.0, std::abs(fd)))
            << w.capsules()[static_cast<std::size_t>(d.capsule)].label << " / " << d.obstacle << ", joint " << i
            << ", d = " << d.distance;
      }
    }
  }
}

}  // namespace
}  // namespace mcv::geometry
