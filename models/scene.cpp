// Scene element kinds: parameter tables, checks and the door's force model (see scene.h). No Simbody here; the
// elements' build() live in scene_cart_pole.cpp and scene_door.cpp.

#include "models/scene.h"

#include <algorithm>
#include <sstream>

#include "core/error.h"
#include "core/format.h"
#include "models/spatial.h"

namespace mcv::models {

std::string SceneParameter::check(double v) const {
  const std::string unit_text = unit.empty() ? "" : " (" + unit + ")";
  if (!std::isfinite(v)) return "expected a finite number" + unit_text;
  if (flag) return v == 0.0 || v == 1.0 ? "" : "expected true or false";
  const bool below = lower_open ? !(v > lower) : v < lower;
  if (!below && v <= upper) return "";
  if (lower == 0.0 && std::isinf(upper)) {
    return (lower_open ? "expected a positive number" : "expected a non-negative number") + unit_text;
  }
  std::ostringstream o;
  o << "expected a number in " << (lower_open ? "(" : "[") << format_number(lower) << ", " << format_number(upper)
    << "]" << unit_text;
  return o.str();
}

const SceneParameter* SceneElementKind::find(const std::string& key) const {
  for (const SceneParameter& p : parameters)
    if (p.key == key) return &p;
  return nullptr;
}

std::vector<std::string> SceneElementKind::keys() const {
  std::vector<std::string> out;
  for (const SceneParameter& p : parameters) out.push_back(p.key);
  for (const SceneCloudsParameter& c : clouds) out.push_back(c.key);
  return out;
}

bool CarriedObject::at(const Eigen::Isometry3d& X, const Eigen::Vector3d& w, const Eigen::Vector3d& v,
                       const Eigen::Isometry3d& target) const {
  const double position = (X.translation() - target.translation()).norm();
  const double angle = Eigen::AngleAxisd(target.linear().transpose() * X.linear()).angle();
  return position <= position_tolerance && angle <= orientation_tolerance && v.norm() <= rest_speed &&
         w.norm() <= rest_rate;
}

SceneFieldProblem SceneElement::problem() const {
  for (const SceneParameter& p : kind().parameters) {
    const std::string what = p.check(p.get(*this));
    if (!what.empty()) return {p.key, what};
  }
  return check_fields();
}

void SceneElement::validate() const {
  const SceneFieldProblem bad = problem();
  if (!bad) return;
  const SceneParameter* p = kind().find(bad.key);
  const std::string value = p == nullptr ? "" : ", found " + format_number(p->get(*this));
  throw InputError("scene." + kind().name + "." + bad.field() + ": " + bad.what + value);
}

bool SceneSpec::stiff() const {
  return std::any_of(elements.begin(), elements.end(), [](const auto& e) { return e->stiff(); });
}

const std::vector<const SceneElementKind*>& scene_element_kinds() {
  static const std::vector<const SceneElementKind*> kinds = {&CartPoleSpec::kind_info(), &DoorSpec::kind_info(),
                                                             &PickPlaceSpec::kind_info(), &WipeSpec::kind_info()};
  return kinds;
}

const SceneElementKind* find_scene_element_kind(const std::string& name) {
  for (const SceneElementKind* k : scene_element_kinds())
    if (k->name == name) return k;
  return nullptr;
}

// ---- cart-pole ------------------------------------------------------------------------------------------------

const SceneElementKind& CartPoleSpec::kind_info() {
  static const SceneElementKind kind = [] {
    using C = CartPoleSpec;
    SceneElementKind k;
    k.name = "cart_pole";
    k.doc = "the balance cart-pole: a cart welded to the end effector, a pole on the unactuated pin PolePin";
    k.parameters = {
        scene_number<C>("cart_mass", &C::cart_mass, "kg", "the cart, a point mass at the end effector", 0.0,
                        INFINITY, true),
        scene_number<C>("pole_mass", &C::pole_mass, "kg", "the pole (a point mass at its tip unless uniform_pole)",
                        0.0, INFINITY, true),
        scene_number<C>("pole_length", &C::pole_length, "m", "pin to tip", 0.0, INFINITY, true),
        scene_flag<C>("uniform_pole", &C::uniform_pole, "true: a uniform rod instead of a tip mass"),
        scene_number<C>("pin_damping", &C::pin_damping, "N m s/rad", "viscous damping of PolePin", 0.0),
    };
    k.make = [] { return std::make_shared<C>(); };
    return k;
  }();
  return kind;
}

// ---- door -----------------------------------------------------------------------------------------------------

const SceneElementKind& DoorSpec::kind_info() {
  static const SceneElementKind kind = [] {
    using D = DoorSpec;
    SceneElementKind k;
    k.name = "door";
    k.doc = "a door slab on the vertical revolute hinge DoorHinge, its handle held through a 6-axis bushing";
    auto hinge = [](std::string key, double HingeModel::*field, std::string unit, std::string doc, double lower,
                    double upper, bool open) {
      return scene_number_via(
          std::move(key), [field](const SceneElement& e) { return static_cast<const D&>(e).hinge.*field; },
          [field](SceneElement& e, double v) { static_cast<D&>(e).hinge.*field = v; }, std::move(unit),
          std::move(doc), lower, upper, open);
    };
    constexpr double inf = INFINITY;
    k.parameters = {
        scene_number<D>("handle_x", &D::handle_x, "m", "handle, world x", -2.0, 2.0),
        scene_number<D>("handle_y", &D::handle_y, "m", "handle, world y", -2.0, 2.0),
        scene_number<D>("handle_height", &D::handle_height, "m", "handle, world z", 0.05, 2.0),
        scene_number<D>("radius", &D::radius, "m", "hinge to handle (the true value; the designer gets the range)",
                        0.05, 2.0),
        scene_number<D>("radius_lower", &D::radius_lower, "m", "lower end of the radius range the task states",
                        0.05, 2.0),
        scene_number<D>("radius_upper", &D::radius_upper, "m", "upper end of the radius range the task states",
                        0.05, 2.0),
        scene_number<D>("mass", &D::mass, "kg", "the slab", 0.0, 1000.0, true),
        scene_number<D>("thickness", &D::thickness, "m", "the slab", 0.0, 0.5, true),
        scene_number<D>("height", &D::height, "m", "the slab", 0.0, 4.0, true),
        scene_number<D>("slab_bottom", &D::slab_bottom, "m", "world z of the slab's lower edge (the handle on the slab)",
                        0.0, 4.0),
        scene_number<D>("handle_margin", &D::handle_margin, "m", "slab beyond the handle", 0.0, 1.0),
        hinge("spring_stiffness", &HingeModel::spring_stiffness, "N m/rad", "k_ts", 0.0, inf, false),
        hinge("spring_rest_angle", &HingeModel::spring_rest_angle, "rad", "q_s0", -M_PI, M_PI, false),
        hinge("dynamic_friction", &HingeModel::dynamic_friction, "N m", "k_df", 0.0, inf, false),
        hinge("friction_rate", &HingeModel::friction_rate, "rad/s", "qd0 of tanh(qd / qd0)", 0.0, inf, true),
        hinge("static_friction", &HingeModel::static_friction, "N m", "breakaway excess at rest", 0.0, inf, false),
        hinge("stribeck_rate", &HingeModel::stribeck_rate, "rad/s", "rate over which the excess fades", 0.0, inf,
              true),
        hinge("viscous_friction", &HingeModel::viscous_friction, "N m s/rad", "viscous", 0.0, inf, false),
        hinge("catch_torque", &HingeModel::catch_torque, "N m", "the catch, against opening", 0.0, inf, false),
        hinge("catch_angle", &HingeModel::catch_angle, "rad", "the catch holds over [0, catch_angle]", 0.0, 1.0,
              true),
        hinge("stop_stiffness", &HingeModel::stop_stiffness, "N m/rad", "door frame stop at 0", 0.0, inf, true),
        hinge("stop_damping", &HingeModel::stop_damping, "N m s/rad", "door frame stop at 0", 0.0, inf, false),
        scene_flag<D>("grasped", &D::grasped, "the gripper holds the handle (bushing) and starts there"),
        scene_number<D>("grasp_offset", &D::grasp_offset, "m", "grasp point along the end effector's approach axis",
                        0.0, 0.5),
        scene_number<D>("grasp_rotational_stiffness", &D::grasp_rotational_stiffness, "N m/rad", "bushing", 0.0,
                        inf, true),
        scene_number<D>("grasp_rotational_damping", &D::grasp_rotational_damping, "N m s/rad", "bushing", 0.0),
        scene_number<D>("grasp_translational_stiffness", &D::grasp_translational_stiffness, "N/m", "bushing", 0.0,
                        inf, true),
        scene_number<D>("grasp_translational_damping", &D::grasp_translational_damping, "N s/m", "bushing", 0.0),
    };
    k.make = [] { return std::make_shared<D>(); };
    return k;
  }();
  return kind;
}

SceneFieldProblem DoorSpec::check_fields() const {
  if (radius_lower > radius_upper) return {"radius_lower", "expected radius_lower <= radius_upper"};
  if (radius < radius_lower || radius > radius_upper) {
    return {"radius", "expected the true radius inside the stated range [" + format_number(radius_lower) + ", " +
                          format_number(radius_upper) + "] m"};
  }
  if (handle_height < slab_bottom || handle_height > slab_bottom + height) {
    return {"handle_height", "expected the handle on the slab, between slab_bottom " + format_number(slab_bottom) +
                                 " m and slab_bottom + height " + format_number(slab_bottom + height) + " m"};
  }
  return {};
}

std::string DoorSpec::admit_trial_value(const std::string& key) {
  if (key != "radius" || (radius >= radius_lower && radius <= radius_upper)) return "";
  radius_lower = std::min(radius_lower, radius);
  radius_upper = std::max(radius_upper, radius);
  return "the stated radius range widened to [" + format_number(radius_lower) + ", " + format_number(radius_upper) +
         "] m to contain the true radius";
}

Eigen::Vector3d DoorSpec::hinge_position() const { return {handle_x, handle_y - radius, handle_height}; }
Eigen::Vector3d DoorSpec::handle_position() const { return {handle_x, handle_y, handle_height}; }

Eigen::Isometry3d DoorSpec::handle_pose(double q) const {
  // The home pose's orientation (robots-and-scenes.md): rpy [pi/2, 0, pi/2]: approach (z) along world +x, the
  // end effector's y axis along world z, its x axis along world y.
  const Eigen::Matrix3d R_grasp = rpy_to_rotation(Eigen::Vector3d(M_PI / 2, 0.0, M_PI / 2));
  const Eigen::Matrix3d Rq = Eigen::AngleAxisd(q, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Rq * R_grasp;
  X.translation() = hinge_position() + Rq * (handle_position() - hinge_position());
  return X;
}

// ---- the hinge force model ------------------------------------------------------------------------------------
// Static friction is set-valued at rest (any torque up to the breakaway level holds the door), which no smooth
// ODE represents. Regularised as is usual for dry friction: the dynamic term k_df tanh(qd / qd0) is a steep
// viscous law of slope k_df / qd0 near rest, and the static excess k_s exp(-(qd / v_s)^2) tanh(qd / qd0) raises
// the breakaway level to k_df + k_s (5 N m with the facts) and fades to the sliding level k_df over the Stribeck
// rate v_s. Under a net torque below breakaway the door creeps at about tau qd0 / (k_df + k_s) (at most 1e-3
// rad/s = 0.06 deg/s with the facts' qd0), far below anything the success criteria resolve; the price is
// stiffness (slope 5000 N m s/rad), which is why the door is stiff() and runs on an error-controlled integrator.

double HingeModel::spring(double q) const { return -spring_stiffness * (q - spring_rest_angle); }

double HingeModel::friction(double qd) const {
  const double s = std::tanh(qd / friction_rate);
  const double v = qd / stribeck_rate;
  return -(dynamic_friction + static_friction * std::exp(-v * v)) * s - viscous_friction * qd;
}

// The catch holds against opening with catch_torque up to 0.8 catch_angle and releases by a C1 smoothstep over
// the last fifth (a jump would be a discontinuity in the integrated dynamics and their linearisation); it also
// holds the closed door against the frame (q < 0).
double HingeModel::latch(double q) const {
  const double start = 0.8 * catch_angle;
  if (q <= start) return -catch_torque;
  if (q >= catch_angle) return 0.0;
  const double x = (q - start) / (catch_angle - start);
  return -catch_torque * (1.0 - x * x * (3.0 - 2.0 * x));
}

double HingeModel::stop(double q, double qd) const {
  return q < 0.0 ? -stop_stiffness * q - stop_damping * qd : 0.0;
}

double HingeModel::torque(double q, double qd) const { return spring(q) + friction(qd) + latch(q) + stop(q, qd); }

}  // namespace mcv::models
