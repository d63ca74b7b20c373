// The scene elements' and success kinds' sentences for designers (task_words.h).

#include "synth/task_words.h"

#include <cmath>
#include <sstream>

#include "core/format.h"
#include "models/plant.h"
#include "models/spatial.h"

namespace mcv::synth {
namespace {

// Four digits: what a designer reads in prompts; poses and positions a design aims at to nine.
std::string fmt(double v) { return format_number(v, 4); }
std::string fmt_vector(const Eigen::VectorXd& x) { return format_vector(x, 4); }
std::string fine(const Eigen::VectorXd& x) {
  return format_vector((x.array() + 0.0).matrix(), 9);  // + 0.0: no "-0" (rotation_to_rpy's pitch of a flip)
}

std::string cart_pole_in_words(const models::CartPoleSpec& cp, const exec::TaskSpec& task) {
  std::ostringstream o;
  o << "\nScene: a cart-pole: cart_mass " << fmt(cp.cart_mass) << " kg, pole_mass " << fmt(cp.pole_mass) << " kg ("
    << (cp.uniform_pole ? "a uniform rod" : "a point mass at the tip") << "), pole_length " << fmt(cp.pole_length)
    << " m, pin_damping " << fmt(cp.pin_damping) << " N m s/rad; pole joint \"" << task.balance.pole_joint
    << "\".\n";
  return o.str();
}

// The door as a designer may know it: the handle, the hinge's line and the radius only as the stated range (the
// scene's true radius is never shown), the hinge's force model and the grasp.
std::string door_in_words(const models::DoorSpec& d) {
  std::ostringstream o;
  const models::HingeModel& h = d.hinge;
  o << "\nScene: a door on a vertical hinge \"DoorHinge\" (0 = closed, positive = opening anticlockwise seen from "
       "above): the handle at (" << fmt(d.handle_x) << ", " << fmt(d.handle_y) << ") m at height "
    << fmt(d.handle_height) << " m, the hinge at (" << fmt(d.handle_x) << ", " << fmt(d.handle_y)
    << " - r) with the radius r only known to lie in [" << fmt(d.radius_lower) << ", " << fmt(d.radius_upper)
    << "] m; the hinge resists with a catch of " << fmt(h.catch_torque) << " N m up to " << fmt(h.catch_angle)
    << " rad, a closing spring of " << fmt(h.spring_stiffness) << " N m/rad about " << fmt(h.spring_rest_angle)
    << " rad, dry friction of " << fmt(h.dynamic_friction) << " N m (" << fmt(h.dynamic_friction + h.static_friction)
    << " N m at breakaway) and viscous friction of " << fmt(h.viscous_friction) << " N m s/rad.\n";
  if (d.grasped)
    o << "Scene: the grasp: the fingers hold the handle " << fmt(d.grasp_offset) << " m ahead of the end-effector "
         "frame along its z axis through a bushing of " << fmt(d.grasp_translational_stiffness) << " N/m and "
      << fmt(d.grasp_rotational_stiffness) << " N m/rad (damping " << fmt(d.grasp_translational_damping)
      << " N s/m, " << fmt(d.grasp_rotational_damping) << " N m s/rad); wrench sensor \"Grasp\" (in "
         "measured_ee_wrench).\n";
  return o.str();
}

// The open_door criterion, with the arm's joint position and effort limits it refers to.
std::string open_door_criterion_in_words(const exec::TaskSpec& task) {
  const exec::OpenDoorCriterion& c = task.open_door;
  const models::Plant plant(task.plant_spec());
  std::ostringstream o;
  o << "Success criterion (open_door): " << c.hinge_joint << " at least " << fmt(c.min_angle * 180.0 / M_PI)
    << " deg within the " << fmt(task.duration) << " s run; peak grasp force (sensor \"" << c.grasp_sensor
    << "\") at most " << fmt(c.max_grasp_force) << " N; peak |tau_i| at most " << fmt(c.torque_limit_fraction)
    << " x the effort limits " << fmt_vector(plant.effort_limits()) << " N m, and no control tick may clip a "
       "torque at its limit; every arm joint with position limits "
       "stays more than " << fmt(c.joint_limit_margin) << " rad inside them (";
  bool first = true;
  for (int i = 0; i < plant.n_arm(); ++i) {
    const models::JointInfo& j = plant.joints()[i];
    if (!std::isfinite(j.lower) || !std::isfinite(j.upper)) continue;
    o << (first ? "" : ", ") << j.name << " [" << fmt(j.lower) << ", " << fmt(j.upper) << "] rad";
    first = false;
  }
  o << (first ? "none" : "") << "; the others are continuous).\n";
  return o.str();
}


// The pick-and-place scene: every obstacle the arm must keep clear of (the boxes by centre and size, the clouds
// by their points), the cube, the gripper frame, the pick and place poses of the gripper frame and the rule by
// which the grasp sensor (measured_grasp) attaches and releases the cube.
std::string pick_place_in_words(const models::PickPlaceSpec& s) {
  std::ostringstream o;
  o << "\nScene: pick and place: world-aligned obstacle boxes (centre, full size in m): ";
  bool first = true;
  for (const models::SceneObstacle& b : s.collision_obstacles()) {
    o << (first ? "" : "; ") << "\"" << b.name << "\" ";
    first = false;
    if (!b.points.empty()) {
      o << "the convex hull of the points [";
      for (std::size_t i = 0; i < b.points.size(); ++i) o << (i ? ", " : "") << fine(b.points[i]);
      o << "]";
      continue;
    }
    o << "centred at " << fine(b.center) << " size " << fine(b.size);
    if (b.mount) o << " (the table the arm is mounted on, its top at z = " << format_number(s.table_height, 9) << ")";
    else if (b.support) o << " (the cube rests on it)";
  }
  o << ".\n";
  const models::CarriedObject c = *s.carried_object();
  const Eigen::Vector3d approach = s.grasp_orientation().col(2), x_axis = s.grasp_orientation().col(0);
  o << "Scene: the cube (side " << format_number(s.cube_size, 9) << " m) lies on the goal box; the gripper frame is "
    << "tool_offset " << fine(c.tool.translation()) << " m on the end-effector frame (along its z axis); the "
    << "gripper frame's pick pose [roll, pitch, yaw, x, y, z] = " << fine(models::pose_from_transform(c.grasp))
    << " (the cube's centre; grasp from above: the end effector's z axis along world " << fine(approach)
    << ", its x axis along world " << fine(x_axis) << "), its place pose = " << fine(models::pose_from_transform(c.place))
    << " (the cube's centre on the table at (" << format_number(s.place_x, 9) << ", " << format_number(s.place_y, 9)
    << ")); the gripper holds the cube (measured_grasp[\"held\"] = 1) from the first tick at which the gripper frame "
       "is within " << format_number(c.position_tolerance, 9) << " m and " << format_number(c.orientation_tolerance, 9)
    << " rad of the pick pose while slower than " << format_number(c.rest_speed, 9) << " m/s and "
    << format_number(c.rest_rate, 9) << " rad/s, and releases it (measured_grasp[\"placed\"] = 1) on the same terms "
       "at the place pose; while held the cube is bounded by a capsule about the gripper frame's z axis, radius "
    << format_number(c.bounding_radius, 9) << " m, half length " << format_number(c.half_length, 9) << " m.\n";
  return o.str();
}

// The pick_and_place criterion: picked, placed, and the clearance in continuous time with the exempt pairs.
std::string pick_place_criterion_in_words(const exec::TaskSpec& task) {
  std::ostringstream o;
  o << "Success criterion (pick_and_place): within the " << fmt(task.duration) << " s run the gripper picks the "
       "cube at the pick pose and places it at the place pose (the grasp sensor's rule above); every link of the "
       "arm (conservative capsules) and the cube while held keep at least d_min = "
    << format_number(task.pick_and_place.clearance, 9)
    << " m from every obstacle at all times, between the control ticks as well (not checked: the table against "
       "the base and the first joint's link, and the held cube against the table and the goal box, which it is "
       "picked from and put down on).\n";
  return o.str();
}

std::string balance_criterion_in_words(const exec::TaskSpec& task) {
  const exec::BalanceCriterion& b = task.balance;
  std::ostringstream o;
  o << "Success criterion (balance): |" << b.pole_joint << "| below " << fmt(b.angle_tolerance) << " rad from "
    << fmt(b.settle_time) << " s on to the end of the " << fmt(task.duration) << " s run; the end effector's x "
    << "and z within " << fmt(b.ee_xz_tolerance) << " m of the start and its orientation within "
    << fmt(b.ee_orientation_tolerance) << " rad over the run; its y within " << fmt(b.ee_y_max_deviation)
    << " m of the start over the run and within " << fmt(b.ee_y_final_tolerance) << " m at the end.\n";
  return o.str();
}

// The wiping board as a designer may know it (the contact's parameters included) and the wipe criterion.
std::string wipe_in_words(const models::WipeSpec& w) {
  std::ostringstream o;
  o << "\nScene: a wiping board, its top face at height " << fmt(w.board_height) << " m, " << fmt(w.board_length)
    << " m along x by " << fmt(w.board_width) << " m along y centred at (" << fmt(w.board_x) << ", " << fmt(w.board_y)
    << "); a strip of marks " << fmt(w.marks_width) << " m wide from (" << fmt(w.marks_x) << ", "
    << fmt(w.marks_y_start) << ") to (" << fmt(w.marks_x) << ", " << fmt(w.marks_y_end) << "); the eraser's tip "
    << fmt(w.eraser_offset) << " m ahead of the end-effector frame along its z axis, erasing within "
    << fmt(w.eraser_radius) << " m of the tip at a normal force of at least " << fmt(w.erase_force)
    << " N; contact stiffness " << fmt(w.contact.stiffness) << " N/m, damping " << fmt(w.contact.damping)
    << " N s/m, friction coefficient " << fmt(w.contact.friction) << "; wrench sensor \"Contact\" (in "
       "measured_ee_wrench).\n";
  return o.str();
}

std::string wipe_criterion_in_words(const exec::TaskSpec& task) {
  const exec::WipeCriterion& c = task.wipe;
  std::ostringstream o;
  o << "Success criterion (wipe): the desired wrench [0, 0, 0, 0, 0, -" << fmt(c.desired_force)
    << "] N; at least " << fmt(c.min_erased_fraction) << " of the mark cells erased within the "
    << fmt(task.duration) << " s run; the normal force (sensor \"" << c.contact_sensor << "\") within ["
    << fmt(c.band_low * c.desired_force) << ", " << fmt(c.band_high * c.desired_force) << "] N over at least "
    << fmt(c.min_band_fraction) << " of the wiping path after first contact; peak normal force at most "
    << fmt(c.max_force) << " N; no control tick may clip a torque at its limit.\n";
  return o.str();
}

template <class Element>
SceneElementWords words_of(std::string (*f)(const Element&, const exec::TaskSpec&)) {
  return [f](const models::SceneElement& e, const exec::TaskSpec& t) { return f(static_cast<const Element&>(e), t); };
}

template <class Element>
SceneElementWords words_of(std::string (*f)(const Element&)) {
  return [f](const models::SceneElement& e, const exec::TaskSpec&) { return f(static_cast<const Element&>(e)); };
}

}  // namespace

const std::map<std::string, SceneElementWords>& scene_element_words() {
  static const std::map<std::string, SceneElementWords> m = {
      {models::CartPoleSpec::kind_info().name, words_of(&cart_pole_in_words)},
      {models::DoorSpec::kind_info().name, words_of(&door_in_words)},
      {models::PickPlaceSpec::kind_info().name, words_of(&pick_place_in_words)},
      {models::WipeSpec::kind_info().name, words_of(&wipe_in_words)}};
  return m;
}

const std::map<std::string, CriterionWords>& criterion_words() {
  static const std::map<std::string, CriterionWords> m = {{"balance", &balance_criterion_in_words},
                                                          {"open_door", &open_door_criterion_in_words},
                                                          {"pick_and_place", &pick_place_criterion_in_words},
                                                          {"wipe", &wipe_criterion_in_words}};
  return m;
}

}  // namespace mcv::synth
