#pragma once
// The arm's clearance from a task's scene (issue 10): the link capsules against every obstacle the scene's
// elements declare (models::SceneElement::collision_obstacles), with the carried object (CarriedObject) joining
// the arm while held, checked over whole runs in continuous time.
//
// Pairs left out: a mount obstacle (the table) against the links whose height no joint changes (the base and
// the first joint's link: the arm stands on the table); the held object against the support obstacles (it is
// picked from and put down on them). The carried object rests (not an obstacle: the gripper must touch it),
// is attached by CarriedObject's rule at the grasp and detached at the place pose, and is bounded while held by
// its capsule about the gripper frame (CarriedObject).
//
// Continuous time: between consecutive ticks every link moves from its pose at t_k to its pose at t_{k+1}
// linearly (FCL's CCDM_LINEAR: translation interpolated, rotation about a fixed axis at a constant rate). A pair
// whose distance at t_k exceeds the clearance by more than the largest displacement of any point of its capsule
// over the interval cannot reach the clearance in it (a distance is 1-Lipschitz in the points' motion) and is
// skipped; every other pair is swept by conservative advancement with its capsule inflated by the clearance, and
// where that reports contact the smallest distance after the reported instant (a 32-point grid refined by golden
// section on the interpolated motion) decides, so that the method's tolerance is not reported as a violation. The
// links' real motion between 1 ms ticks departs from that interpolation by second-order terms (|qddot| T^2 / 8 of
// joint angle, ~1e-6 rad at the arms' accelerations): a stated approximation, not a bound.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "geometry/collision_world.h"
#include "models/plant.h"

namespace mcv::geometry {

// Links the mount obstacle is not checked against (base and first-joint links of `arm`).
std::vector<std::string> mounted_links(models::ArmType arm);

enum class CarryPhase { kResting, kHeld, kPlaced };
const char* to_string(CarryPhase p);  // "resting" | "held" | "placed"

// The clearance of one run.
struct RunClearance {
  double min_distance = INFINITY;  // smallest distance at the ticks, m
  double min_time = 0.0;
  std::string min_link, min_obstacle;
  bool violated = false;           // some distance below the clearance, at a tick or between ticks
  double violation_time = 0.0;     // the first one
  double violation_distance = 0.0; // the distance there (at the interpolated link poses between ticks)
  std::string violation_link, violation_obstacle;
  bool between_ticks = false;      // the first violation lies strictly between two ticks
  double pick_time = NAN, place_time = NAN;  // attach and detach times (NaN: did not happen)
  long pairs_swept = 0, pairs_skipped = 0;
};

class SceneCollision {
 public:
  // The capsules of plant.spec().arm against the obstacles of plant.spec().scene (plus the carried object).
  // Throws mcv::InputError naming the obstacle's field for a bad obstacle (e.g. a flat point cloud).
  explicit SceneCollision(const models::Plant& plant);
  ~SceneCollision();

  bool has_obstacles() const;
  bool carries() const { return carried_.has_value(); }
  // The world of one phase (the held object is a capsule of the kHeld world only).
  const CollisionWorld& world(CarryPhase phase) const;
  // The field a distance's obstacle comes from (for messages).
  const std::string& obstacle_field(int obstacle) const;

  // The phase after a tick with the gripper at the plant's current state, coming from `phase`.
  CarryPhase next_phase(const models::Plant& plant, CarryPhase phase) const;

  // The run given by ticks (times, q, qdot of the plant's coordinates), from phase `initial`. `plant` is used
  // for kinematics (its state is changed). clearance >= 0.
  RunClearance check_run(models::Plant& plant, const std::vector<double>& times, const std::vector<Eigen::VectorXd>& q,
                         const std::vector<Eigen::VectorXd>& qdot, double clearance,
                         CarryPhase initial = CarryPhase::kResting) const;

 private:
  std::string ee_frame_;
  std::optional<models::CarriedObject> carried_;
  std::vector<std::string> fields_;
  std::unique_ptr<CollisionWorld> free_, held_;
};

// The first obstacle that overlaps the arm (a non-exempt capsule-obstacle distance below 0) at the plant's current
// state: its field and what is wrong; nullopt when none.
struct StartOverlap {
  std::string field, what;
};
std::optional<StartOverlap> start_overlap(const models::Plant& plant);
// Throws mcv::InputError "<field>: the obstacle overlaps the arm at its start configuration (<link> at <d> m)"
// when any non-exempt capsule-obstacle distance is negative at the plant's current state.
void check_start_clear(const models::Plant& plant);

}  // namespace mcv::geometry
