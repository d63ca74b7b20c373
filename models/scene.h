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
#include <cmath>
#include <functional>
#include <memory>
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

struct SceneElementKind {
  std::string name;  // the key under scene: ("cart_pole", "door")
  std::string doc;
  std::vector<SceneParameter> parameters;
  std::function<std::shared_ptr<SceneElement>()> make;  // an element with every parameter at its default

  const SceneParameter* find(const std::string& key) const;  // nullptr when unknown
  std::vector<std::string> keys() const;
};

// A problem with one field of an element: the parameter's key (empty: none) and what was expected.
struct SceneFieldProblem {
  std::string key;
  std::string what;
  explicit operator bool() const { return !key.empty(); }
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

  Eigen::Vector3d hinge_position() const;   // world, at handle height
  Eigen::Vector3d handle_position() const;  // world, closed door
  // The handle frame in the world with the door at angle q: the grasp orientation rotated by q about z.
  Eigen::Isometry3d handle_pose(double q) const;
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
