#include "geometry/scene_collision.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/format.h"
#include "models/spatial.h"

namespace mcv::geometry {
namespace {

struct Built {
  std::vector<Obstacle> obstacles;
  std::vector<std::string> fields;
  std::vector<bool> support, mount;
};

Built scene_obstacles(const models::SceneSpec& scene) {
  Built b;
  for (const auto& e : scene.elements) {
    for (const models::SceneObstacle& o : e->collision_obstacles()) {
      b.obstacles.push_back(o.points.empty() ? box_obstacle(o.field, o.center, o.size)
                                             : point_cloud_obstacle(o.field, o.points));
      b.obstacles.back().name = o.name;
      b.fields.push_back(o.field);
      b.support.push_back(o.support);
      b.mount.push_back(o.mount);
    }
  }
  return b;
}

std::unique_ptr<CollisionWorld> make_world(std::vector<Capsule> capsules, const Built& b, models::ArmType arm,
                                           bool last_is_held) {
  const std::vector<std::string> mounted = mounted_links(arm);
  auto w = std::make_unique<CollisionWorld>(capsules, b.obstacles);
  for (std::size_t i = 0; i < capsules.size(); ++i) {
    const bool held = last_is_held && i + 1 == capsules.size();
    const bool on_mount = std::find(mounted.begin(), mounted.end(), capsules[i].link) != mounted.end();
    for (std::size_t j = 0; j < b.obstacles.size(); ++j)
      if ((held && b.support[j]) || (!held && on_mount && b.mount[j]))
        w->exempt(static_cast<int>(i), static_cast<int>(j));
  }
  return w;
}

}  // namespace

namespace {

struct Dip {
  double fraction = 0.0, distance = INFINITY;
};

// The smallest distance of a pair over [from_fraction, 1] of the interpolated motion: kDipGrid samples, then a
// golden-section refinement about the best one.
constexpr int kDipGrid = 32;
Dip deepest(const CollisionWorld& w, int capsule, int obstacle, const Eigen::Isometry3d& a, const Eigen::Isometry3d& b,
            double from_fraction) {
  auto at = [&](double s) { return w.pair_distance(capsule, obstacle, interpolate_pose(a, b, s)).distance; };
  Dip best;
  const double step = (1.0 - from_fraction) / kDipGrid;
  for (int k = 0; k <= kDipGrid; ++k) {
    const double s = from_fraction + k * step, d = at(s);
    if (d < best.distance) best = {s, d};
  }
  double lo = std::max(from_fraction, best.fraction - step), hi = std::min(1.0, best.fraction + step);
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  for (int it = 0; it < 30 && hi - lo > 1e-9; ++it) {
    const double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
    const double d1 = at(x1), d2 = at(x2);
    if (d1 < best.distance) best = {x1, d1};
    if (d2 < best.distance) best = {x2, d2};
    (d1 < d2 ? hi : lo) = d1 < d2 ? x2 : x1;
  }
  return best;
}

}  // namespace

std::vector<std::string> mounted_links(models::ArmType arm) {
  if (arm == models::ArmType::kKinovaGen3) return {"base_link", "shoulder_link"};
  return {"panda_link0", "panda_link1"};
}

const char* to_string(CarryPhase p) {
  switch (p) {
    case CarryPhase::kResting: return "resting";
    case CarryPhase::kHeld: return "held";
    case CarryPhase::kPlaced: return "placed";
  }
  return "?";
}

SceneCollision::SceneCollision(const models::Plant& plant) : ee_frame_(plant.ee_frame_name()) {
  const models::SceneSpec& scene = plant.spec().scene;
  for (const auto& e : scene.elements)
    if (auto c = e->carried_object()) carried_ = c;
  const Built b = scene_obstacles(scene);
  fields_ = b.fields;
  std::vector<Capsule> capsules = arm_capsules(plant.spec().arm);
  free_ = make_world(capsules, b, plant.spec().arm, false);
  if (carried_) {
    const Eigen::Vector3d axis = carried_->tool.linear().col(2) * carried_->half_length;
    capsules.push_back(Capsule{ee_frame_, "held " + carried_->name, carried_->tool.translation() - axis,
                               carried_->tool.translation() + axis, carried_->bounding_radius});
    held_ = make_world(capsules, b, plant.spec().arm, true);
  }
}

SceneCollision::~SceneCollision() = default;

bool SceneCollision::has_obstacles() const { return !free_->obstacles().empty(); }

const CollisionWorld& SceneCollision::world(CarryPhase phase) const {
  return phase == CarryPhase::kHeld && held_ ? *held_ : *free_;
}

const std::string& SceneCollision::obstacle_field(int obstacle) const {
  return fields_.at(static_cast<std::size_t>(obstacle));
}

CarryPhase SceneCollision::next_phase(const models::Plant& plant, CarryPhase phase) const {
  if (!carried_ || phase == CarryPhase::kPlaced) return phase;
  const Eigen::Isometry3d X_ee = models::transform_from_pose(plant.ee_pose());
  const Eigen::Isometry3d X = X_ee * carried_->tool;
  const models::Vector6d twist = plant.ee_twist();
  const Eigen::Vector3d w = twist.head<3>();
  const Eigen::Vector3d v = twist.tail<3>() + w.cross(X.translation() - X_ee.translation());
  const Eigen::Isometry3d& target = phase == CarryPhase::kResting ? carried_->grasp : carried_->place;
  if (!carried_->at(X, w, v, target)) return phase;
  return phase == CarryPhase::kResting ? CarryPhase::kHeld : CarryPhase::kPlaced;
}

namespace {

void note_violation(RunClearance& r, double t, double d, const std::string& link, const std::string& obstacle,
                    bool between) {
  if (r.violated) return;
  r.violated = true;
  r.violation_time = t;
  r.violation_distance = d;
  r.violation_link = link;
  r.violation_obstacle = obstacle;
  r.between_ticks = between;
}

}  // namespace

RunClearance SceneCollision::check_run(models::Plant& plant, const std::vector<double>& times,
                                       const std::vector<Eigen::VectorXd>& q, const std::vector<Eigen::VectorXd>& qdot,
                                       double clearance, CarryPhase initial) const {
  require(times.size() == q.size() && q.size() == qdot.size(), "SceneCollision::check_run: ragged run");
  require(std::isfinite(clearance) && clearance >= 0.0, "SceneCollision::check_run: expected a clearance >= 0");
  RunClearance r;
  CarryPhase phase = initial;
  std::vector<Eigen::Isometry3d> poses;
  std::vector<PairDistance> dist;
  for (std::size_t k = 0; k < times.size(); ++k) {
    plant.set_state(q[k], qdot[k]);
    const CarryPhase before = phase;
    phase = next_phase(plant, phase);
    if (before != phase) (phase == CarryPhase::kHeld ? r.pick_time : r.place_time) = times[k];
    const CollisionWorld& w = world(phase);
    poses = w.link_poses(plant);
    dist = w.distances(poses);
    for (const PairDistance& d : dist) {
      const std::string& link = w.capsules()[static_cast<std::size_t>(d.capsule)].label;
      const std::string& obstacle = w.obstacles()[static_cast<std::size_t>(d.obstacle)].name;
      if (d.distance < r.min_distance) {
        r.min_distance = d.distance;
        r.min_time = times[k];
        r.min_link = link;
        r.min_obstacle = obstacle;
      }
      if (d.distance < clearance) note_violation(r, times[k], d.distance, link, obstacle, false);
    }
    if (k + 1 == times.size() || r.violated) continue;
    // The interval [t_k, t_k+1] in this phase's world.
    plant.set_state(q[k + 1], qdot[k + 1]);
    const std::vector<Eigen::Isometry3d> next = w.link_poses(plant);
    for (const PairDistance& d : dist) {
      const auto i = static_cast<std::size_t>(d.capsule);
      if (d.distance - clearance > displacement_bound(w.capsules()[i], poses[i], next[i])) {
        ++r.pairs_skipped;
        continue;
      }
      ++r.pairs_swept;
      const SweepHit h = w.sweep_pair(d.capsule, d.obstacle, poses[i], next[i], clearance);
      if (!h.hit) continue;
      // Conservative advancement stops where the distance comes within its tolerance of the clearance: the
      // violation (if any) is the smallest distance after that instant, found on a fine grid.
      const Dip dip = deepest(w, d.capsule, d.obstacle, poses[i], next[i], h.fraction);
      if (dip.distance >= clearance) continue;
      note_violation(r, times[k] + dip.fraction * (times[k + 1] - times[k]), dip.distance, w.capsules()[i].label,
                     w.obstacles()[static_cast<std::size_t>(d.obstacle)].name, true);
    }
  }
  return r;
}

std::optional<StartOverlap> start_overlap(const models::Plant& plant) {
  const SceneCollision sc(plant);
  const CollisionWorld& w = sc.world(CarryPhase::kResting);
  if (w.obstacles().empty()) return std::nullopt;
  for (const PairDistance& d : w.distances(w.link_poses(plant))) {
    if (d.distance >= 0.0) continue;
    return StartOverlap{sc.obstacle_field(d.obstacle),
                        "the obstacle \"" + w.obstacles()[static_cast<std::size_t>(d.obstacle)].name +
                            "\" overlaps the arm at its start configuration (" +
                            w.capsules()[static_cast<std::size_t>(d.capsule)].label + " at " +
                            format_number(d.distance) + " m)"};
  }
  return std::nullopt;
}

void check_start_clear(const models::Plant& plant) {
  if (const auto o = start_overlap(plant)) throw InputError(o->field + ": " + o->what);
}

}  // namespace mcv::geometry
