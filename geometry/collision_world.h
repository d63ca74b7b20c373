#pragma once
// Distances between the arm's link capsules and the scene's convex obstacles on FCL (issue 10).
//
// Signed distance d of every capsule-obstacle pair with its witness points (world frame) and the unit normal n,
// the direction in which moving the capsule's witness point increases d; the gradient of d in joint space is
// dd/dq = n' J_p(q), J_p the translational Jacobian of the capsule's witness point (zero columns for joints after
// its link; ../shared/data/collision-geometry.md). It is discontinuous where the closest feature pair switches.
// Capsule-box pairs are computed in closed form (the box's signed distance minimised along the segment, a convex
// function): FCL's libccd aborts the process on some overlapping capsule-box poses. Capsule-hull pairs follow
// PITFALLS.md's recipe for FCL 0.7: unsigned distance at tolerance 1e-10 (accurate when separated), and only on
// overlap the signed distance (EPA) at 1e-6.
//
// sweep(): a continuous check of every pair between two sets of link poses (consecutive control ticks), each link
// moving linearly (translation interpolated, rotation by slerp), with the capsule radii inflated by a clearance:
// whether, and at what fraction of the interval, the clearance is first violated. Boxes: conservative
// advancement on the closed-form distance with displacement_bound() as the speed bound; hulls: FCL's
// conservative advancement (CCDM_LINEAR).

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "geometry/capsules.h"
#include "geometry/hull.h"
#include "models/plant.h"

namespace mcv::geometry {

struct Obstacle {
  enum class Shape { kBox, kConvex };
  std::string name;
  Shape shape = Shape::kBox;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  // obstacle frame in the world
  Eigen::Vector3d size = Eigen::Vector3d::Zero();          // kBox: full side lengths, centred on the frame, m
  ConvexHull hull;                                         // kConvex: in the obstacle frame
};

// A box obstacle; throws mcv::InputError naming `name` for a non-positive or non-finite side.
Obstacle box_obstacle(const std::string& name, const Eigen::Vector3d& centre, const Eigen::Vector3d& size);
// A convex obstacle: the hull of a point cloud given in world coordinates (throws as convex_hull does).
Obstacle point_cloud_obstacle(const std::string& name, const std::vector<Eigen::Vector3d>& points);

struct PairDistance {
  int capsule = -1, obstacle = -1;
  double distance = 0.0;                                     // signed: negative when overlapping, m
  Eigen::Vector3d on_capsule = Eigen::Vector3d::Zero();      // witness points, world
  Eigen::Vector3d on_obstacle = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();          // unit; d grows as the capsule point moves along it
};

struct SweepHit {
  bool hit = false;
  double fraction = 1.0;  // first violation of the clearance, in [0, 1] of the interval (1 when none)
  int capsule = -1, obstacle = -1;
};

// The pose at fraction s in [0, 1] between a and b (translation interpolated, rotation by slerp), and the largest
// displacement of any point of capsule c over that motion (its centre's, plus the rotation angle times the reach).
Eigen::Isometry3d interpolate_pose(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double s);
double displacement_bound(const Capsule& c, const Eigen::Isometry3d& a, const Eigen::Isometry3d& b);

class CollisionWorld {
 public:
  // Throws mcv::InputError for a capsule with a negative or non-finite radius, or an obstacle FCL cannot take.
  CollisionWorld(std::vector<Capsule> capsules, std::vector<Obstacle> obstacles);
  ~CollisionWorld();
  CollisionWorld(const CollisionWorld&) = delete;
  CollisionWorld& operator=(const CollisionWorld&) = delete;

  const std::vector<Capsule>& capsules() const { return capsules_; }
  const std::vector<Obstacle>& obstacles() const { return obstacles_; }

  // Leaves the pair (capsule, obstacle) out of distances(), closest() and sweep() (a held object and the surface
  // it rests on, the arm's base and the table it is mounted on).
  void exempt(int capsule, int obstacle);
  bool exempted(int capsule, int obstacle) const;

  // The world pose of each capsule's link at the plant's current state (one entry per capsule).
  std::vector<Eigen::Isometry3d> link_poses(const models::Plant& plant) const;
  // Every capsule-obstacle pair that is not exempt, capsule-major. Thread safe (nothing is cached between calls).
  std::vector<PairDistance> distances(const std::vector<Eigen::Isometry3d>& link_poses) const;
  // The pair of smallest signed distance.
  PairDistance closest(const std::vector<Eigen::Isometry3d>& link_poses) const;
  // Continuous check between two link-pose sets (see above); clearance >= 0, m.
  SweepHit sweep(const std::vector<Eigen::Isometry3d>& from, const std::vector<Eigen::Isometry3d>& to,
                 double clearance) const;

  // The continuous check of one pair (as sweep()).
  SweepHit sweep_pair(int capsule, int obstacle, const Eigen::Isometry3d& from, const Eigen::Isometry3d& to,
                      double clearance) const;
  // The distance of one pair at its capsule's link pose.
  PairDistance pair_distance(int capsule, int obstacle, const Eigen::Isometry3d& link_pose) const;

  // dd/dq (1 x nq) of pair `d` at the plant's current state (the state the distances were computed at).
  Eigen::RowVectorXd gradient(const models::Plant& plant, const PairDistance& d) const;

 private:
  struct Impl;
  std::vector<Capsule> capsules_;
  std::vector<Obstacle> obstacles_;
  std::vector<char> exempt_;  // capsule-major
  std::unique_ptr<Impl> impl_;
};

}  // namespace mcv::geometry
