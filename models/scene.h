#pragma once
// Scene elements: the objects a task puts around the arm (the balance cart-pole, the door), each a registered
// kind that declares its parameters once (YAML key, unit, default, admissible range), checks its values, builds
// itself into the Simbody system (models/scene_builder.h, inside models/ only) and names its joints, bodies and
// wrench sensors. The task reader, the plant and the prompts loop over the registry: nothing dispatches on an
// element's name. No Simbody type appears here (PITFALLS.md).
//
// Adding a kind: a SceneElement subclass with its fields, a SceneElementKind (parameters bound to the fields with
// scene_number / scene_flag), its build() in a models/scene_<kind>.cpp, and one line in scene_element_kinds().

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace mcv::models {

class SceneBuilder;  // models/scene_builder.h (Simbody; models/ only)
class SceneElement;

// One parameter of an element kind: a number (or a flag stored as 0/1) in a closed range, the lower end open
// when lower_open (masses, lengths: > 0).
struct SceneParameter {
  std::string key;   // the YAML key under scene.<kind>
  std::string unit;  // "kg", "m", "N m/rad", ... ("" for flags and pure numbers)
  std::string doc;
  bool flag = false;
  double lower = -INFINITY, upper = INFINITY;
  bool lower_open = false;
  std::function<double(const SceneElement&)> get;
  std::function<void(SceneElement&, double)> set;

  // "" when v is admissible, else what was expected, e.g. "expected a positive number (kg)".
  std::string check(double v) const;
};

// A parameter that is a list of point clouds (a perception-style obstacle input): each cloud a list of world
// points [x, y, z] (m). Its checks (enough points, a volume) are the element's check_fields().
using PointCloud = std::vector<Eigen::Vector3d>;
struct SceneCloudsParameter {
  std::string key;
  std::string doc;
  std::function<const std::vector<PointCloud>&(const SceneElement&)> get;
  std::function<void(SceneElement&, std::vector<PointCloud>)> set;
};

struct SceneElementKind {
  std::string name;  // the key under scene: ("cart_pole", "door", "pick_and_place")
  std::string doc;
  std::vector<SceneParameter> parameters;
  std::vector<SceneCloudsParameter> clouds;  // list-of-point-cloud parameters (usually none)
  std::function<std::shared_ptr<SceneElement>()> make;  // an element with every parameter at its default

  const SceneParameter* find(const std::string& key) const;  // nullptr when unknown
  std::vector<std::string> keys() const;  // parameters, then clouds
};

// A problem with one field of an element: the parameter's key (empty: none) and what was expected; `index` the
// entry of a list parameter ("obstacle_clouds[1]"), -1 for none.
struct SceneFieldProblem {
  std::string key;
  std::string what;
  int index = -1;
  explicit operator bool() const { return !key.empty(); }
  std::string field() const { return index < 0 ? key : key + "[" + std::to_string(index) + "]"; }
};

// A convex collision obstacle a scene element declares (plain data: geometry/ builds the FCL shapes from it and
// checks the arm's link capsules against it): a world-aligned box, or the convex hull of a point cloud.
struct SceneObstacle {
  std::string name;     // "table", "goal_box", "obstacle", "obstacle_clouds[0]"
  std::string field;    // the element's field it comes from, for errors ("scene.pick_and_place.obstacle_clouds[0]")
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // box centre (world, m)
  Eigen::Vector3d size = Eigen::Vector3d::Zero();    // box full sides (m); unused for a cloud
  PointCloud points;    // non-empty: the hull of these world points instead of a box
  // A surface objects rest on (the table, the goal box): an object the gripper carries is not checked against
  // it (it is put down on it and picked up from it).
  bool support = false;
  // The surface the arm is mounted on (the table): not checked against the links whose height no joint changes
  // (the base and the link of the first, vertical-axis joint).
  bool mount = false;
};

// An object the gripper carries (issue 10): it joins the arm's collision geometry while held. The gripper frame
// is `tool` on the end-effector frame. It is attached when the gripper frame comes within position_tolerance
// and orientation_tolerance of `grasp` while nearly at rest (|v| <= rest_speed, |w| <= rest_rate) and detached
// on the same terms at `place`. While held it is bounded by a capsule about the gripper frame's origin (the
// object's centre is held there): the segment +-half_length along the gripper's z axis, radius bounding_radius.
// Not simulated dynamically (massless).
struct CarriedObject {
  std::string name;
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d grasp = Eigen::Isometry3d::Identity(), place = Eigen::Isometry3d::Identity();  // world
  double bounding_radius = 0.0;  // m
  double half_length = 0.0;      // m
  double position_tolerance = 0.01, orientation_tolerance = 0.05;  // m, rad
  double rest_speed = 0.01, rest_rate = 0.05;                      // m/s, rad/s
  // Whether a gripper frame pose X (world) with twist [w; v] is at `target` on the terms above.
  bool at(const Eigen::Isometry3d& X, const Eigen::Vector3d& w, const Eigen::Vector3d& v,
          const Eigen::Isometry3d& target) const;
};

class SceneElement {
 public:
  virtual ~SceneElement() = default;
  virtual const SceneElementKind& kind() const = 0;
  virtual std::shared_ptr<SceneElement> clone() const = 0;
  // Checks across fields beyond each parameter's range (e.g. the door's radius inside the range the task states).
  virtual SceneFieldProblem check_fields() const { return {}; }
  // Adds the element's bodies, joints, force elements and sensors to the plant being built.
  virtual void build(SceneBuilder& builder) const = 0;
  // True when the element's forces are stiff enough that the fixed-step explicit rules at the control period are
  // unstable (the door's regularised dry friction): TaskSpec::plant_spec() then picks an error-controlled one.
  virtual bool stiff() const { return false; }
  // The convex obstacles the arm must keep clear of (none by default), and the object the gripper carries.
  virtual std::vector<SceneObstacle> collision_obstacles() const { return {}; }
  virtual std::optional<CarriedObject> carried_object() const { return std::nullopt; }

  // A generalisation trial set parameter `key` to a new value (bench generalise): adjust what the task states
  // about it so that the trial is a well-posed task of the same kind (e.g. the door widens the radius range it
  // states to contain a new true radius). Returns what was adjusted, in words ("" for nothing).
  virtual std::string admit_trial_value(const std::string& key) {
    (void)key;
    return "";
  }

  // The first problem: a parameter outside its range, or check_fields().
  SceneFieldProblem problem() const;
  // Throws mcv::InputError "scene.<kind>.<key>: <what>, found <value>" on problem().
  void validate() const;
};

// Every registered kind, in registration order; find_scene_element_kind returns nullptr for an unknown name.
const std::vector<const SceneElementKind*>& scene_element_kinds();
const SceneElementKind* find_scene_element_kind(const std::string& name);

// A number parameter read and written through `get` and `set` (a field of the element or of a struct in it).
inline SceneParameter scene_number_via(std::string key, std::function<double(const SceneElement&)> get,
                                       std::function<void(SceneElement&, double)> set, std::string unit,
                                       std::string doc, double lower = -INFINITY, double upper = INFINITY,
                                       bool lower_open = false) {
  SceneParameter p;
  p.key = std::move(key);
  p.unit = std::move(unit);
  p.doc = std::move(doc);
  p.lower = lower;
  p.upper = upper;
  p.lower_open = lower_open;
  p.get = std::move(get);
  p.set = std::move(set);
  return p;
}

// A number parameter bound to a double field of Element.
template <class Element>
SceneParameter scene_number(std::string key, double Element::*field, std::string unit, std::string doc,
                            double lower = -INFINITY, double upper = INFINITY, bool lower_open = false) {
  return scene_number_via(
      std::move(key), [field](const SceneElement& e) { return static_cast<const Element&>(e).*field; },
      [field](SceneElement& e, double v) { static_cast<Element&>(e).*field = v; }, std::move(unit), std::move(doc),
      lower, upper, lower_open);
}

// A flag parameter bound to a bool field of Element.
template <class Element>
SceneParameter scene_flag(std::string key, bool Element::*field, std::string doc) {
  SceneParameter p;
  p.key = std::move(key);
  p.doc = std::move(doc);
  p.flag = true;
  p.lower = 0.0;
  p.upper = 1.0;
  p.get = [field](const SceneElement& e) { return (static_cast<const Element&>(e).*field) ? 1.0 : 0.0; };
  p.set = [field](SceneElement& e, double v) { static_cast<Element&>(e).*field = v != 0.0; };
  return p;
}

// The balance cart-pole (ARCHITECTURE.md, robots-and-scenes.md): the cart welded to the end effector, the pole on
// the unactuated pin "PolePin" whose axis is the world x axis at the home pose; PolePin = 0 is the pole pointing
// up along world z. Bodies "Cart" and "Pole". models/scene_cart_pole.cpp.
class CartPoleSpec final : public SceneElement {
 public:
  double cart_mass = 0.1;    // kg
  double pole_mass = 0.01;   // kg, a point mass at the pole's tip unless uniform_pole
  double pole_length = 0.25; // m
  bool uniform_pole = false; // true: a uniform rod (COM at length/2, I = m l^2 / 12)
  double pin_damping = 0.0;  // N m s/rad

  static const SceneElementKind& kind_info();
  const SceneElementKind& kind() const override { return kind_info(); }
  std::shared_ptr<SceneElement> clone() const override { return std::make_shared<CartPoleSpec>(*this); }
  void build(SceneBuilder& builder) const override;
};

// The door's hinge torque (N m, positive opening) at hinge angle q (rad, 0 closed, positive opening
// anticlockwise seen from above) and rate qd (rad/s): the force model of robots-and-scenes.md, regularised
// (see DoorSpec). A pure function, so tests compare it with hand-computed values; the Simbody force element
// calls it.
struct HingeModel {
  double spring_stiffness = 1.5;    // k_ts, N m/rad
  double spring_rest_angle = -1.5;  // q_s0, rad: spring torque -k_ts (q - q_s0) (closes the door)
  double dynamic_friction = 3.0;    // k_df, N m: -k_df tanh(qd / qd0)
  double friction_rate = 0.001;     // qd0, rad/s
  double static_friction = 2.0;     // N m: the breakaway excess over dynamic friction at rest
  double stribeck_rate = 0.01;      // rad/s: the rate over which the static excess fades
  double viscous_friction = 1.0;    // N m s/rad
  double catch_torque = 15.0;       // N m, resisting opening over the first catch_angle
  double catch_angle = 0.02;        // rad
  double stop_stiffness = 1e4;      // N m/rad: the door frame, a one-sided stop at q = 0
  double stop_damping = 10.0;       // N m s/rad, only while q < 0

  double torque(double q, double qd) const;
  // The parts, for tests and plots.
  double spring(double q) const;
  double friction(double qd) const;   // dynamic + static (Stribeck) + viscous
  double latch(double q) const;       // the catch
  double stop(double q, double qd) const;
};

// The door of the open-door skill (robots-and-scenes.md, issue 11): a slab on a vertical revolute hinge
// "DoorHinge" (no named frame on the hinge line: only "Handle"); seen from above the handle is at (handle_x,
// handle_y) at height handle_height, the hinge at (handle_x, handle_y - radius), the door opening anticlockwise
// (positive DoorHinge). The slab (mass, thickness, height) reaches from the hinge past the handle by handle_margin. The hinge carries HingeModel. When
// grasped, the gripper holds the handle through a stiff damped 6-axis bushing (Simbody Force::LinearBushing)
// standing in for the fingers: frame "Handle" on the door, the grasp frame grasp_offset along the end effector's
// approach (z) axis; the arm starts at the inverse-kinematics solution that puts the grasp frame on the handle
// with the approach axis along world +x (towards the closed door) and the end effector's y axis vertical (the
// home pose's orientation). Wrench sensor "Grasp": what the handle applies to the gripper. models/scene_door.cpp.
class DoorSpec final : public SceneElement {
 public:
  double handle_x = 0.8, handle_y = 0.2;  // m, seen from above
  double handle_height = 0.5;             // m
  double radius = 0.4;                    // m, hinge to handle
  double radius_lower = 0.3, radius_upper = 0.5;  // m: the range the task states; radius must lie in it
  double mass = 1.0;                      // kg
  double thickness = 0.016, height = 0.815;  // m, the slab
  // m, world z of the slab's lower edge: the slab stands above the floor and the handle is on it. (A pin about the
  // vertical on the ground: the slab's vertical placement moves its centre of mass up or down the hinge line,
  // which changes no moment about the hinge.)
  double slab_bottom = 0.0925;
  double handle_margin = 0.05;            // m, slab beyond the handle
  HingeModel hinge;
  bool grasped = true;
  // m along the end effector's approach axis: the fingers' grasp point. 0.14 m as the original's tool (robots-and-
  // scenes.md); it also keeps the Gen3's start away from the stretched, wrist-singular (q6 ~ 0) reach that a bare
  // end_effector_link at the handle needs.
  double grasp_offset = 0.14;
  // Bushing: rotation [rx, ry, rz] then translation [px, py, pz] of the handle frame in the grasp frame.
  double grasp_rotational_stiffness = 50.0;      // N m/rad, each axis
  double grasp_rotational_damping = 0.2;         // N m s/rad
  double grasp_translational_stiffness = 2e4;    // N/m
  double grasp_translational_damping = 100.0;    // N s/m

  static const SceneElementKind& kind_info();
  const SceneElementKind& kind() const override { return kind_info(); }
  std::shared_ptr<SceneElement> clone() const override { return std::make_shared<DoorSpec>(*this); }
  SceneFieldProblem check_fields() const override;
  void build(SceneBuilder& builder) const override;
  bool stiff() const override { return true; }
  // A true radius outside the stated range widens the range to contain it (the designer is told a range that
  // holds the truth, as in the nominal task).
  std::string admit_trial_value(const std::string& key) override;

  Eigen::Vector3d hinge_position() const;   // world, at handle height
  Eigen::Vector3d handle_position() const;  // world, closed door
  // The handle frame in the world with the door at angle q: the grasp orientation rotated by q about z.
  Eigen::Isometry3d handle_pose(double q) const;
};

// Safe pick and place (issue 10, robots-and-scenes.md): a table (its top at table_height, the arm mounted on it),
// a goal box on the table carrying a cube (side cube_size) to pick from its top, one obstacle box standing on the
// table, further obstacles given as point clouds (convex hulls), and the place position on the table. The gripper
// grasps top-down: its frame grasp_offset along the end effector's approach (z) axis, the approach pointing down
// (world -z), the end effector's x axis along world +y (the home orientation turned by +90 deg about world y).
// The cube's grasp pose is its centre on the goal box, its place pose its centre on the table at
// (place_x, place_y). Frames (measured_body_poses): "Table", "GoalBox", "Obstacle", "PickPose", "PlacePose"
// (orientation the grasp's). No dynamics: the obstacles are static and the cube is massless (CarriedObject).
// Checks: positive sizes (the registry), every cloud >= 4 affinely independent points, the obstacle and the goal
// box on the table; an obstacle overlapping the arm's start is found where the arm is known
// (geometry::check_start_clear). models/scene_pick_place.cpp.
class PickPlaceSpec final : public SceneElement {
 public:
  double table_height = 0.0;                       // m, the top surface (the arm's base stands on it)
  double table_x = 0.3, table_y = 0.0;             // m, centre of the table seen from above
  double table_length = 1.6, table_width = 1.6;    // m, along x and y
  double table_thickness = 0.05;                   // m
  double goal_x = 0.6, goal_y = 0.0;               // m, the goal box's centre seen from above
  double goal_length = 0.1, goal_width = 0.1, goal_height = 0.052;  // m (centre z 0.026 on a table at 0)
  double obstacle_x = 0.4, obstacle_y = 0.3;       // m
  double obstacle_length = 0.1, obstacle_width = 0.1, obstacle_height = 0.202;  // m (centre z 0.101)
  double cube_size = 0.05;                         // m
  double place_x = 0.25, place_y = 0.55;           // m, the cube's centre seen from above when placed
  double grasp_offset = 0.14;                      // m along the approach axis (the original's tool)
  double attach_position_tolerance = 0.01;         // m
  double attach_orientation_tolerance = 0.05;      // rad
  double rest_speed = 0.01;                        // m/s
  double rest_rate = 0.05;                         // rad/s
  std::vector<PointCloud> obstacle_clouds;         // world points, each cloud a convex obstacle

  static const SceneElementKind& kind_info();
  const SceneElementKind& kind() const override { return kind_info(); }
  std::shared_ptr<SceneElement> clone() const override { return std::make_shared<PickPlaceSpec>(*this); }
  SceneFieldProblem check_fields() const override;
  void build(SceneBuilder& builder) const override;
  std::vector<SceneObstacle> collision_obstacles() const override;
  std::optional<CarriedObject> carried_object() const override;

  Eigen::Matrix3d grasp_orientation() const;   // world, top-down
  Eigen::Isometry3d pick_pose() const;         // the gripper frame at the grasp (the cube's centre)
  Eigen::Isometry3d place_pose() const;
};

// The eraser's contact with the wiping board (issue 11): a penalty force element of ours standing in for
// Simbody's compliant contact (whose Brick-on-HalfSpace springs sit per vertex, PITFALLS.md), acting at the
// eraser's tip. With d the tip's depth below the board's top (m) and v its velocity (world, m/s), inside the
// board's outline:
//   normal    f_n = max(0, stiffness d + damping (-v_z))            for d > 0, else 0 (N, along world +z)
//   friction  f_t = -friction f_n tanh(|v_t| / slip_velocity) v_t / |v_t|   (v_t = (v_x, v_y); 0 at rest)
// (a Kelvin-Voigt spring-damper that never pulls, and Coulomb friction regularised over slip_velocity, as the
// door's hinge friction). A pure function of the tip's state, so tests compare it with hand-computed forces and
// the success evaluation recomputes it from recorded states.
struct ContactModel {
  double stiffness = 1e4;       // N/m
  double damping = 100.0;       // N s/m
  double friction = 0.5;        // Coulomb coefficient
  double slip_velocity = 0.01;  // m/s
  // The force [fx, fy, fz] (world) on the eraser at depth d with tip velocity v.
  Eigen::Vector3d force(double depth, const Eigen::Vector3d& v) const;
};

// Wipe the board (issue 11, robots-and-scenes.md): a horizontal board (board_length along x by board_width along
// y, its top at board_height, centred at (board_x, board_y)) and an eraser on the end effector: its tip
// eraser_offset along the end effector's approach (z) axis, a disc of eraser_radius about the tip that erases.
// The board carries a strip of marks: cells of cell_size x cell_size covering the rectangle centred at
// (marks_x, y) for y from marks_y_start to marks_y_end, marks_width along x. A cell is erased when the tip passes
// within eraser_radius of its centre (horizontally) with a normal force >= erase_force (1 N, the contact threshold
// of a public wiping benchmark): evaluated on recorded runs (exec/success.h, the wipe kind). The arm starts
// top-down (the approach along world -z, the end effector's x along world +y) with the tip start_gap above the
// board over the strip's start (marks_x, marks_y_start). Frames (measured_body_poses): "Board" (centre of the top
// face) and "Eraser" (the tip, on the end effector). Wrench sensor "Contact": what the board applies to the end
// effector, about its origin (part of measured_ee_wrench). Checks: the strip inside the board, the board clear
// of the arm's base (which stands at the origin below z = 0.15 m). models/scene_wipe.cpp.
class WipeSpec final : public SceneElement {
 public:
  double board_x = 0.5, board_y = 0.0;            // m, centre seen from above
  double board_height = 0.1;                      // m, world z of the top face
  double board_length = 0.5, board_width = 0.8;   // m, along x and y
  double board_thickness = 0.02;                  // m
  ContactModel contact;
  double eraser_offset = 0.14;                    // m, tip along the approach axis (the original's tool)
  double eraser_radius = 0.025;                   // m, the erasing disc
  double erase_force = 1.0;                       // N
  double marks_x = 0.5;                           // m, centre line of the strip
  double marks_y_start = -0.2, marks_y_end = 0.2; // m
  double marks_width = 0.02;                      // m, along x
  double cell_size = 0.01;                        // m
  double start_gap = 0.0;                         // m, tip above the board at the start

  static const SceneElementKind& kind_info();
  const SceneElementKind& kind() const override { return kind_info(); }
  std::shared_ptr<SceneElement> clone() const override { return std::make_shared<WipeSpec>(*this); }
  SceneFieldProblem check_fields() const override;
  void build(SceneBuilder& builder) const override;
  // The regularised friction is steep at rest (slope friction f_n / slip_velocity).
  bool stiff() const override { return true; }

  Eigen::Matrix3d eraser_orientation() const;       // world, top-down
  Eigen::Isometry3d start_pose() const;             // the tip's start (world)
  std::vector<Eigen::Vector2d> mark_cells() const;  // centres (x, y), row by row along the strip
  bool over_board(const Eigen::Vector3d& p) const;  // p's (x, y) inside the board's outline
};

// A static box welded to the ground (obstacles, tables). Body named `name`.
struct BoxSpec {
  std::string name;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // world, m
  Eigen::Vector3d size = Eigen::Vector3d::Zero();    // full extents, m
};

struct SceneSpec {
  std::vector<std::shared_ptr<const SceneElement>> elements;  // in scene order (their joints follow the arm's)
  std::vector<BoxSpec> boxes;

  void add(const SceneElement& e) { elements.push_back(e.clone()); }
  // The first element of type T, or nullptr.
  template <class T>
  const T* find() const {
    for (const auto& e : elements)
      if (const T* p = dynamic_cast<const T*>(e.get())) return p;
    return nullptr;
  }
  bool stiff() const;  // any element stiff()
};

}  // namespace mcv::models
