#include "geometry/collision_world.h"

#include <fcl/fcl.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "models/spatial.h"

namespace mcv::geometry {
namespace {

using Geometry = std::shared_ptr<fcl::CollisionGeometryd>;

constexpr double kSeparatedTolerance = 1e-10;  // PITFALLS.md: accurate separated distances
constexpr double kSignedTolerance = 1e-6;      // PITFALLS.md: EPA aborts at <= 1e-8
constexpr double kPointCapsule = 1e-9;         // shorter segments are spheres, m
constexpr int kAdvanceSteps = 1000;            // conservative advancement on boxes
constexpr double kAdvanceTolerance = 1e-9;     // m: within this of the clearance counts as reaching it

// The capsule's own frame relative to its link: the segment's midpoint, z along p1 -> p2.
Eigen::Isometry3d capsule_frame(const Capsule& c) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = 0.5 * (c.p1 + c.p2);
  const Eigen::Vector3d axis = c.p2 - c.p1;
  if (axis.norm() > kPointCapsule)
    X.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis.normalized()).toRotationMatrix();
  return X;
}

Geometry capsule_geometry(const Capsule& c, double inflate) {
  const double length = (c.p2 - c.p1).norm();
  if (length <= kPointCapsule) return std::make_shared<fcl::Sphered>(c.radius + inflate);
  return std::make_shared<fcl::Capsuled>(c.radius + inflate, length);
}

Geometry obstacle_geometry(const Obstacle& o) {
  if (o.shape == Obstacle::Shape::kBox) return std::make_shared<fcl::Boxd>(o.size.x(), o.size.y(), o.size.z());
  auto vertices = std::make_shared<std::vector<fcl::Vector3d>>(o.hull.vertices.begin(), o.hull.vertices.end());
  auto faces = std::make_shared<std::vector<int>>();
  for (const auto& t : o.hull.triangles) faces->insert(faces->end(), {3, t[0], t[1], t[2]});
  return std::make_shared<fcl::Convexd>(vertices, static_cast<int>(o.hull.triangles.size()), faces, true);
}

// Signed distance of a point to a centred box of half sides e (negative inside).
double box_sd(const Eigen::Vector3d& p, const Eigen::Vector3d& e) {
  const Eigen::Vector3d q = p.cwiseAbs() - e;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

// The nearest point of the box's surface to p (box frame).
Eigen::Vector3d box_surface_point(const Eigen::Vector3d& p, const Eigen::Vector3d& e) {
  const Eigen::Vector3d q = p.cwiseMax(-e).cwiseMin(e);
  if (q != p) return q;  // outside: the clamp
  Eigen::Index f = 0;
  (e - p.cwiseAbs()).minCoeff(&f);  // inside: onto the nearest face
  Eigen::Vector3d out = p;
  out[f] = p[f] >= 0.0 ? e[f] : -e[f];
  return out;
}

constexpr int kSegmentSearch = 100;  // golden-section steps: (0.618)^100 ~ 1e-21 of the segment

// Capsule (segment a-b in the box frame, radius r) against a centred box: the signed distance to a convex set is
// convex along the segment, so its minimum is found by golden section (to 1e-15 of the segment); the capsule's
// witness lies r from there towards the box. Used for every capsule-box pair instead of FCL: libccd's GJK and EPA
// assert and abort the process on some overlapping capsule-box poses (seen on a held cube driven through the
// obstacle; PITFALLS.md reports the EPA case), and the closed form is exact and cheaper.
PairDistance capsule_box(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r,
                                 const Eigen::Vector3d& e) {
  double lo = 0.0, hi = 1.0;
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  auto f = [&](double u) { return box_sd(a + u * (b - a), e); };
  for (int i = 0; i < kSegmentSearch && hi - lo > 1e-15; ++i) {
    const double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
    (f(x1) <= f(x2) ? hi : lo) = f(x1) <= f(x2) ? x2 : x1;
  }
  double u = 0.5 * (lo + hi);
  if (f(0.0) <= f(u)) u = 0.0;
  if (f(1.0) < f(u)) u = 1.0;
  const Eigen::Vector3d p = a + u * (b - a), q = box_surface_point(p, e);
  const double sd = f(u);
  Eigen::Vector3d n = p - q;  // outward when p is outside, inward when inside
  n = n.norm() > 0.0 ? Eigen::Vector3d((sd >= 0.0 ? 1.0 : -1.0) * n.normalized()) : Eigen::Vector3d::UnitZ();
  PairDistance d;
  d.distance = sd - r;
  d.on_capsule = p - r * n;
  d.on_obstacle = q;
  d.normal = n;
  return d;
}

fcl::DistanceResultd query(const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b) {
  fcl::DistanceRequestd request(true, false, 0.0, 0.0, kSeparatedTolerance);
  fcl::DistanceResultd result;
  fcl::distance(&a, &b, request, result);
  if (result.min_distance > 0.0) return result;
  fcl::DistanceRequestd signed_request(true, true, 0.0, 0.0, kSignedTolerance);
  fcl::DistanceResultd overlap;
  fcl::distance(&a, &b, signed_request, overlap);
  return overlap;
}

}  // namespace

struct CollisionWorld::Impl {
  std::vector<Geometry> capsules, obstacles;
  std::vector<Eigen::Isometry3d> capsule_frames;
};

Obstacle box_obstacle(const std::string& name, const Eigen::Vector3d& centre, const Eigen::Vector3d& size) {
  if (!centre.allFinite()) throw InputError(name + ": expected a finite box centre");
  for (int i = 0; i < 3; ++i)
    if (!(std::isfinite(size[i]) && size[i] > 0.0))
      throw InputError(name + ": expected positive finite box sides, found " + std::to_string(size[i]));
  Obstacle o;
  o.name = name;
  o.shape = Obstacle::Shape::kBox;
  o.pose.translation() = centre;
  o.size = size;
  return o;
}

Obstacle point_cloud_obstacle(const std::string& name, const std::vector<Eigen::Vector3d>& points) {
  Obstacle o;
  o.name = name;
  o.shape = Obstacle::Shape::kConvex;
  o.hull = convex_hull(points, name);
  return o;
}

CollisionWorld::CollisionWorld(std::vector<Capsule> capsules, std::vector<Obstacle> obstacles)
    : capsules_(std::move(capsules)),
      obstacles_(std::move(obstacles)),
      exempt_(capsules_.size() * obstacles_.size(), 0),
      impl_(std::make_unique<Impl>()) {
  for (const Capsule& c : capsules_) {
    if (!(std::isfinite(c.radius) && c.radius >= 0.0) || !c.p1.allFinite() || !c.p2.allFinite())
      throw InputError("capsule " + c.label + ": expected finite end points and a non-negative radius");
    impl_->capsules.push_back(capsule_geometry(c, 0.0));
    impl_->capsule_frames.push_back(capsule_frame(c));
  }
  for (const Obstacle& o : obstacles_) {
    try {
      impl_->obstacles.push_back(obstacle_geometry(o));
    } catch (const std::exception& e) {
      throw InputError("obstacle " + o.name + ": " + e.what());
    }
  }
}

CollisionWorld::~CollisionWorld() = default;

std::vector<Eigen::Isometry3d> CollisionWorld::link_poses(const models::Plant& plant) const {
  std::vector<Eigen::Isometry3d> poses;
  poses.reserve(capsules_.size());
  for (const Capsule& c : capsules_) poses.push_back(models::transform_from_pose(plant.body_pose(c.link)));
  return poses;
}

void CollisionWorld::exempt(int capsule, int obstacle) {
  require(capsule >= 0 && capsule < static_cast<int>(capsules_.size()) && obstacle >= 0 &&
              obstacle < static_cast<int>(obstacles_.size()),
          "CollisionWorld::exempt: no such pair");
  exempt_[static_cast<std::size_t>(capsule) * obstacles_.size() + static_cast<std::size_t>(obstacle)] = 1;
}

bool CollisionWorld::exempted(int capsule, int obstacle) const {
  return exempt_[static_cast<std::size_t>(capsule) * obstacles_.size() + static_cast<std::size_t>(obstacle)] != 0;
}

PairDistance CollisionWorld::pair_distance(int capsule, int obstacle, const Eigen::Isometry3d& link_pose) const {
  const auto i = static_cast<std::size_t>(capsule), j = static_cast<std::size_t>(obstacle);
  const fcl::CollisionObjectd cap(impl_->capsules[i], link_pose * impl_->capsule_frames[i]);
  const fcl::CollisionObjectd obs(impl_->obstacles[j], obstacles_[j].pose);
  const Obstacle& o = obstacles_[j];
  if (o.shape == Obstacle::Shape::kBox) {
    // Closed form in the box frame, back to the world (see capsule_box).
    const Capsule& c = capsules_[i];
    const Eigen::Isometry3d X = o.pose.inverse() * link_pose;
    PairDistance d = capsule_box(X * c.p1, X * c.p2, c.radius, 0.5 * o.size);
    d.capsule = capsule;
    d.obstacle = obstacle;
    d.on_capsule = o.pose * d.on_capsule;
    d.on_obstacle = o.pose * d.on_obstacle;
    d.normal = o.pose.linear() * d.normal;
    return d;
  }
  const fcl::DistanceResultd r = query(cap, obs);
  PairDistance d;
  d.capsule = capsule;
  d.obstacle = obstacle;
  d.distance = r.min_distance;
  d.on_capsule = r.nearest_points[0];
  d.on_obstacle = r.nearest_points[1];
  const Eigen::Vector3d gap = d.on_capsule - d.on_obstacle;
  if (gap.norm() > 0.0) d.normal = (d.distance >= 0.0 ? 1.0 : -1.0) * gap.normalized();
  return d;
}

std::vector<PairDistance> CollisionWorld::distances(const std::vector<Eigen::Isometry3d>& link_poses) const {
  require(link_poses.size() == capsules_.size(), "CollisionWorld::distances: expected one link pose per capsule");
  std::vector<PairDistance> out;
  out.reserve(capsules_.size() * obstacles_.size());
  for (std::size_t i = 0; i < capsules_.size(); ++i)
    for (std::size_t j = 0; j < obstacles_.size(); ++j)
      if (!exempted(static_cast<int>(i), static_cast<int>(j)))
        out.push_back(pair_distance(static_cast<int>(i), static_cast<int>(j), link_poses[i]));
  return out;
}

PairDistance CollisionWorld::closest(const std::vector<Eigen::Isometry3d>& link_poses) const {
  const std::vector<PairDistance> all = distances(link_poses);
  require(!all.empty(), "CollisionWorld::closest: no capsule-obstacle pair");
  return *std::min_element(all.begin(), all.end(),
                           [](const PairDistance& a, const PairDistance& b) { return a.distance < b.distance; });
}

Eigen::Isometry3d interpolate_pose(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double s) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = (1 - s) * a.translation() + s * b.translation();
  X.linear() = Eigen::Quaterniond(a.linear()).slerp(s, Eigen::Quaterniond(b.linear())).toRotationMatrix();
  return X;
}

double displacement_bound(const Capsule& c, const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  const Eigen::Vector3d mid = 0.5 * (c.p1 + c.p2);
  const double reach = 0.5 * (c.p2 - c.p1).norm() + c.radius;
  const double angle = Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
  return (b * mid - a * mid).norm() + angle * reach;
}

SweepHit CollisionWorld::sweep_pair(int capsule, int obstacle, const Eigen::Isometry3d& from,
                                    const Eigen::Isometry3d& to, double clearance) const {
  require(std::isfinite(clearance) && clearance >= 0.0, "CollisionWorld::sweep: expected a clearance >= 0");
  const auto i = static_cast<std::size_t>(capsule), j = static_cast<std::size_t>(obstacle);
  if (obstacles_[j].shape == Obstacle::Shape::kBox) {
    // Conservative advancement on the closed-form distance: over the interpolated motion no point of the
    // capsule moves faster than `rate` per unit of the interval, so the clearance cannot be reached before
    // s + (d(s) - clearance) / rate.
    const double rate = displacement_bound(capsules_[i], from, to);
    double s = 0.0;
    for (int it = 0; it < kAdvanceSteps; ++it) {
      const double gap = pair_distance(capsule, obstacle, interpolate_pose(from, to, s)).distance - clearance;
      if (gap <= kAdvanceTolerance) return SweepHit{true, s, capsule, obstacle};
      if (!(rate > 0.0)) return {};
      s += gap / rate;
      if (s >= 1.0) return {};
    }
    return SweepHit{true, s, capsule, obstacle};  // not resolved: reported, never missed
  }
  fcl::ContinuousCollisionRequestd request(50, 1e-6, fcl::CCDM_LINEAR, fcl::GST_LIBCCD,
                                           fcl::CCDC_CONSERVATIVE_ADVANCEMENT);
  const Geometry cap = capsule_geometry(capsules_[i], clearance);
  const Eigen::Isometry3d a = from * impl_->capsule_frames[i], b = to * impl_->capsule_frames[i];
  fcl::ContinuousCollisionResultd result;
  fcl::continuousCollide(cap.get(), a, b, impl_->obstacles[j].get(), obstacles_[j].pose, obstacles_[j].pose, request,
                         result);
  if (!result.is_collide) return {};
  return SweepHit{true, std::clamp(result.time_of_contact, 0.0, 1.0), capsule, obstacle};
}

SweepHit CollisionWorld::sweep(const std::vector<Eigen::Isometry3d>& from, const std::vector<Eigen::Isometry3d>& to,
                               double clearance) const {
  require(from.size() == capsules_.size() && to.size() == capsules_.size(),
          "CollisionWorld::sweep: expected one link pose per capsule at each end");
  SweepHit best;
  for (std::size_t i = 0; i < capsules_.size(); ++i) {
    for (std::size_t j = 0; j < obstacles_.size(); ++j) {
      if (exempted(static_cast<int>(i), static_cast<int>(j))) continue;
      const SweepHit h = sweep_pair(static_cast<int>(i), static_cast<int>(j), from[i], to[i], clearance);
      if (h.hit && h.fraction < best.fraction) best = h;
    }
  }
  return best;
}

Eigen::RowVectorXd CollisionWorld::gradient(const models::Plant& plant, const PairDistance& d) const {
  require(d.capsule >= 0 && d.capsule < static_cast<int>(capsules_.size()), "CollisionWorld::gradient: bad pair");
  const std::string& link = capsules_[static_cast<std::size_t>(d.capsule)].link;
  const Eigen::MatrixXd J = plant.body_jacobian(link);  // [angular; linear] at the link origin, world frame
  const Eigen::Vector3d r = d.on_capsule - models::transform_from_pose(plant.body_pose(link)).translation();
  // Velocity of the witness point: v_o + w x r = J_v qdot - [r]x J_w qdot.
  Eigen::Matrix3d rx;
  rx << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
  const Eigen::MatrixXd Jp = J.bottomRows(3) - rx * J.topRows(3);
  return d.normal.transpose() * Jp;
}

}  // namespace mcv::geometry
