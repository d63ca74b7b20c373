// The Plant on Simbody (see plant.h). Compiled with -UNDEBUG and C++17 (PITFALLS.md); SimTK names are qualified.
//
// Layout of the Simbody system: one mobilized body per movable URDF joint (Pin about the joint axis, Slider
// along it; the mobilizer frames are rotated so that Simbody's z (Pin) or x (Slider) axis is the URDF axis), links
// on fixed joints merged into their body as fixed frames, then the cart (Weld to the end-effector body) and the
// pole (Pin "PolePin" on the cart); static boxes are frames on Ground. Torques enter through one
// Force::DiscreteForces (its values live in the State, so the system itself stays immutable); gravity and the
// URDF viscous damping through one Force::Custom (GravityAndDamping below: one force element instead of
// Force::Gravity plus one Force::MobilityLinearDamper per joint: ~6 k instructions, ~30 % of the force
// subsystem's cost, fewer per realization with Debian's Simbody, benchmarks/RESULTS.md "Executor").

#include "models/plant.h"

#include <Simbody.h>

#include <cstdlib>
#include <set>

#include "core/error.h"
#include "core/suggest.h"
#include "models/ik.h"
#include "models/scene_builder.h"
#include "models/spatial.h"
#include "models/urdf_loader.h"

namespace mcv::models {

namespace {

constexpr double kGravity = 9.81;  // m/s^2, along -z (PlantOptions::gravity)

struct ArmFacts {
  const char* name;
  const char* ee_link;
};

ArmFacts arm_facts(ArmType arm) {
  switch (arm) {
    case ArmType::kKinovaGen3: return {"kinova_gen3", "end_effector_link"};
    case ArmType::kFrankaPanda: return {"franka_panda", "panda_link8"};
  }
  throw InputError("unknown arm type");
}

Eigen::VectorXd to_eigen(const SimTK::Vector& v) {
  Eigen::VectorXd out(v.size());
  for (int i = 0; i < v.size(); ++i) out[i] = v[i];
  return out;
}

Eigen::MatrixXd to_eigen(const SimTK::Matrix& m) {
  Eigen::MatrixXd out(m.nrow(), m.ncol());
  for (int i = 0; i < m.nrow(); ++i)
    for (int j = 0; j < m.ncol(); ++j) out(i, j) = m(i, j);
  return out;
}

Vector6d spatial_to_eigen(const SimTK::Vec3& angular, const SimTK::Vec3& linear) {
  Vector6d out;
  out << angular[0], angular[1], angular[2], linear[0], linear[1], linear[2];
  return out;
}

// The message is built only on failure: these checks run several times per control tick.
void require_finite(const Eigen::VectorXd& v, const char* what) {
  if (!v.allFinite()) throw InputError(std::string(what) + ": every entry must be finite");
}

// `unknown joint "PolPin"; did you mean "PolePin"? (expected one of ...)`
std::string unknown_name(const char* what, const std::string& name, const std::vector<std::string>& known) {
  const std::string hint = did_you_mean(name, known);
  return std::string("unknown ") + what + " \"" + name + "\"" + (hint.empty() ? "" : "; " + hint) +
         " (expected one of " + join_names(known) + ")";
}

}  // namespace

SimTK::Vec3 to_simtk(const Eigen::Vector3d& v) { return SimTK::Vec3(v[0], v[1], v[2]); }
Eigen::Vector3d to_eigen(const SimTK::Vec3& v) { return Eigen::Vector3d(v[0], v[1], v[2]); }

SimTK::Rotation to_simtk(const Eigen::Matrix3d& R) {
  SimTK::Mat33 m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = R(i, j);
  return SimTK::Rotation(m, true);  // orthonormal by construction (Eigen rotations)
}

SimTK::Transform to_simtk(const Eigen::Isometry3d& X) {
  return SimTK::Transform(to_simtk(Eigen::Matrix3d(X.linear())), to_simtk(Eigen::Vector3d(X.translation())));
}

Eigen::Isometry3d to_eigen(const SimTK::Transform& X) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  const SimTK::Mat33& R = X.R().asMat33();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out.linear()(i, j) = R(i, j);
  out.translation() = to_eigen(X.p());
  return out;
}

// Rigid-body mass properties about the body origin from URDF-style data (inertia about the COM).
SimTK::MassProperties mass_properties(double mass, const Eigen::Vector3d& com, const Eigen::Matrix3d& I) {
  const SimTK::Inertia central(SimTK::Vec3(I(0, 0), I(1, 1), I(2, 2)), SimTK::Vec3(I(0, 1), I(0, 2), I(1, 2)));
  return SimTK::MassProperties(mass, to_simtk(com), central.shiftFromMassCenter(-to_simtk(com), mass));
}

ArmType arm_type_from_name(const std::string& name) {
  std::vector<std::string> names;
  for (ArmType arm : {ArmType::kKinovaGen3, ArmType::kFrankaPanda}) {
    if (name == arm_facts(arm).name) return arm;
    names.push_back(arm_facts(arm).name);
  }
  throw InputError(unknown_name("robot", name, names));
}

const char* to_string(ArmType arm) { return arm_facts(arm).name; }

std::string urdf_path(ArmType arm) {
  const std::string file = std::string(arm_facts(arm).name) + ".urdf";
  if (const char* dir = std::getenv("MCVERIFY_DATA_DIR"); dir != nullptr && *dir != '\0') {
    return std::string(dir) + "/robots/" + file;
  }
  return std::string(MCVERIFY_SOURCE_DIR) + "/models/robots/" + file;
}

Eigen::VectorXd home_configuration(ArmType arm) {
  Eigen::VectorXd q(7);
  switch (arm) {
    case ArmType::kKinovaGen3: q << 0.0, 0.26179939, 3.14159265, -2.26918531, 0.0, 0.9599, 1.57079633; break;
    case ArmType::kFrankaPanda: q << 0.0, -M_PI / 4, 0.0, -3 * M_PI / 4, 0.0, M_PI / 2, M_PI / 4; break;
  }
  return q;
}

// Gravity (-kGravity along world z) on every body, at its origin: [ (R c) x m g; m g ] with c the mass centre in
// the body frame, into `out` (one entry per mobilized body; Ground's is zero). Position stage.
void gravity_body_forces_into(const SimTK::SimbodyMatterSubsystem& matter, const SimTK::State& s,
                              SimTK::Vector_<SimTK::SpatialVec>& out) {
  const int nb = matter.getNumBodies();
  out.resize(nb);
  out[0] = SimTK::SpatialVec(SimTK::Vec3(0), SimTK::Vec3(0));
  for (int b = 1; b < nb; ++b) {
    const SimTK::MobilizedBody& m = matter.getMobilizedBody(SimTK::MobilizedBodyIndex(b));
    const SimTK::MassProperties& mp = m.getBodyMassProperties(s);
    const SimTK::Vec3 f(0.0, 0.0, -kGravity * mp.getMass());
    out[b] = SimTK::SpatialVec(SimTK::cross(m.getBodyRotation(s) * mp.getMassCenter(), f), f);
  }
}

// Gravity and the viscous joint damping -d_i u_i (coordinate i is mobility i; all mobilizers are 1-DoF) as one
// force element. Potential energy: sum of m g z of the mass centres (Force::Gravity's, zero height at z = 0).
class GravityAndDamping : public SimTK::Force::Custom::Implementation {
 public:
  GravityAndDamping(const SimTK::SimbodyMatterSubsystem& matter, bool gravity, Eigen::VectorXd damping)
      : matter_(matter), gravity_(gravity), damping_(std::move(damping)) {}

  void calcForce(const SimTK::State& s, SimTK::Vector_<SimTK::SpatialVec>& body_forces, SimTK::Vector_<SimTK::Vec3>&,
                 SimTK::Vector& mobility_forces) const override {
    if (gravity_) {
      gravity_body_forces_into(matter_, s, scratch_);
      for (int b = 1; b < scratch_.size(); ++b) body_forces[b] += scratch_[b];
    }
    const SimTK::Vector& u = s.getU();
    for (int i = 0; i < static_cast<int>(damping_.size()); ++i) {
      if (damping_[i] != 0.0) mobility_forces[i] -= damping_[i] * u[i];
    }
  }

  SimTK::Real calcPotentialEnergy(const SimTK::State& s) const override {
    if (!gravity_) return 0.0;
    double pe = 0.0;
    for (int b = 1; b < matter_.getNumBodies(); ++b) {
      const SimTK::MobilizedBody& m = matter_.getMobilizedBody(SimTK::MobilizedBodyIndex(b));
      pe += kGravity * m.getBodyMass(s) * m.findMassCenterLocationInGround(s)[2];
    }
    return pe;
  }

 private:
  const SimTK::SimbodyMatterSubsystem& matter_;
  bool gravity_;
  Eigen::VectorXd damping_;
  mutable SimTK::Vector_<SimTK::SpatialVec> scratch_;  // one system per plant, not shared between threads
};

// An explicit Runge-Kutta rule (Butcher tableau, at most kMaxStages stages) for PlantOptions' own integrators.
constexpr int kMaxStages = 3;
struct ExplicitRule {
  int stages = 0;
  double a[kMaxStages][kMaxStages] = {};  // a[i][j], j < i
  double b[kMaxStages] = {};
  double c[kMaxStages] = {};
};

ExplicitRule explicit_rule(PlantOptions::Integrator integrator) {
  ExplicitRule r;
  if (integrator == PlantOptions::Integrator::kExplicitHeun) {  // trapezoidal: k2 at the Euler predictor
    r.stages = 2;
    r.a[1][0] = 1.0;
    r.b[0] = r.b[1] = 0.5;
    r.c[1] = 1.0;
  } else if (integrator == PlantOptions::Integrator::kExplicitKutta3) {  // Kutta's third-order rule
    r.stages = 3;
    r.a[1][0] = 0.5;
    r.a[2][0] = -1.0;
    r.a[2][1] = 2.0;
    r.b[0] = 1.0 / 6.0;
    r.b[1] = 2.0 / 3.0;
    r.b[2] = 1.0 / 6.0;
    r.c[1] = 0.5;
    r.c[2] = 1.0;
  }
  return r;
}

// A named frame fixed on a mobilized body: every URDF link, Cart, Pole and every box.
struct NamedFrame {
  std::string name;
  SimTK::MobilizedBodyIndex body;
  SimTK::Transform X_BF;
};

struct Plant::Impl {
  explicit Impl(const PlantSpec& s);

  // The state queries read: the integrator's while it is in step with the plant, else the plant's own.
  const SimTK::State& current() const { return integrator_live ? integrator->getState() : state; }
  const SimTK::State& realized(SimTK::Stage stage) const {
    const SimTK::State& s = current();
    system.realize(s, stage);
    return s;
  }
  // The state to modify from outside: takes it back from the integrator, which must then start afresh.
  SimTK::State& modifiable() {
    if (integrator_live) {
      state = integrator->getState();
      integrator_live = false;
    }
    return state;
  }
  const NamedFrame& frame(const std::string& name) const;
  Eigen::Isometry3d frame_pose(const NamedFrame& f) const;
  Vector6d frame_velocity(const NamedFrame& f) const;
  Eigen::MatrixXd frame_jacobian(const NamedFrame& f) const;
  // Gravity's body forces at the state (zero without gravity), in a scratch vector valid until the next call.
  const SimTK::Vector_<SimTK::SpatialVec>& gravity_body_forces(const SimTK::State& s) const {
    if (!has_gravity) return zero_body_forces;
    gravity_body_forces_into(matter, s, gravity_scratch);
    return gravity_scratch;
  }
  Vector6d weld_reaction() const;
  void set_torques(SimTK::State& s, const Eigen::VectorXd& tau);
  // One step of length h of the explicit rule on `state` (PlantOptions' own integrators).
  void explicit_step(double h);

  PlantSpec spec;
  RobotDescription robot;
  std::vector<JointInfo> joints;
  int n_arm = 0;
  int nq = 0;

  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter;
  SimTK::GeneralForceSubsystem forces;
  SimTK::Force::DiscreteForces torques;
  bool has_gravity = false;
  SimTK::Constraint::Weld weld;
  bool welded = false;
  SimTK::MobilizedBodyIndex ee_body;
  SimTK::Vector_<SimTK::SpatialVec> zero_body_forces;

  std::vector<SimTK::MobilizedBodyIndex> coordinate_body;  // nq: the body each coordinate moves
  Eigen::VectorXd damping;                                  // nq: viscous coefficients in effect
  std::vector<NamedFrame> frames;
  std::map<std::string, int> frame_by_name;
  int ee_frame = -1;

  SimTK::State state;
  std::unique_ptr<SimTK::Integrator> integrator;
  bool integrator_live = false;
  IntegratorStatistics past_statistics;  // of the integrator's runs before its last initialize()
  bool integrator_initialized = false;   // initialize() has been called at least once
  // PlantOptions' own explicit integrators (rule.stages > 0; `integrator` is then null): the rule, its counters
  // and scratch (stage derivatives kq, ku: nq x stages; start of the step q0, u0).
  ExplicitRule rule;
  IntegratorStatistics explicit_statistics;
  Eigen::MatrixXd kq, ku;
  Eigen::VectorXd q0, u0;

  // The tree for evaluate_dynamics' composite-body mass matrix and hinge-column Jacobian: ancestor_or_self(a, b)
  // for mobilized bodies a, b (Ground included, index 0); scratch of evaluate_dynamics (nb spatial inertias, nq
  // hinge columns about the ground origin).
  std::vector<std::vector<char>> ancestor_or_self;
  std::vector<int> parent_body;  // nb, -1 for Ground
  mutable std::vector<Eigen::Matrix<double, 6, 6>> composite_inertia;
  mutable std::vector<Vector6d> composite_gravity;          // nb: gravity wrench on the subtree, about the origin
  mutable SimTK::Vector_<SimTK::SpatialVec> gravity_scratch;  // nb: gravity on each body, at its origin
  mutable Eigen::Matrix<double, 6, Eigen::Dynamic> hinge;
  Eigen::VectorXd applied_torques;  // n_arm, held since the last advance()/set_applied_torques()
  SimTK::Vector mobility_scratch;   // nq

  // The scene's own force elements (forward_dynamics adds them), wrench sensors and the arm's start.
  std::vector<SimTK::Force> scene_forces;
  struct WrenchSensor {
    std::string name;
    bool at_end_effector = false;
    WrenchReader read;
  };
  std::vector<WrenchSensor> sensors;
  Eigen::VectorXd start_arm;  // n_arm
  mutable SimTK::Vector_<SimTK::SpatialVec> scene_body_forces;
  mutable SimTK::Vector_<SimTK::Vec3> scene_particle_forces;
  mutable SimTK::Vector scene_mobility_forces;

  void add_frame(const std::string& name, SimTK::MobilizedBodyIndex body, const SimTK::Transform& X) {
    require(frame_by_name.count(name) == 0, "scene: body name \"" + name + "\" is used twice");
    frame_by_name[name] = static_cast<int>(frames.size());
    frames.push_back(NamedFrame{name, body, X});
  }
  void build_scene(const Eigen::Isometry3d& X_G_ee_home);
  class Builder;
  // Adds the scene force elements' generalized forces at s (realized to Velocity) to f (nq).
  void add_scene_forces(const SimTK::State& s, SimTK::Vector& f,
                        SimTK::Vector_<SimTK::SpatialVec>& body_forces) const;
  Vector6d sensor_wrench(const WrenchSensor& w) const { return w.read(realized(SimTK::Stage::Velocity)); }
};

// The builder scene elements see: the plant's Impl under construction.
class Plant::Impl::Builder final : public SceneBuilder {
 public:
  Builder(Plant::Impl& p, const Eigen::Isometry3d& X_G_ee_home) : p_(p), X_G_ee_home_(X_G_ee_home) {}
  SimTK::SimbodyMatterSubsystem& matter() override { return p_.matter; }
  SimTK::GeneralForceSubsystem& forces() override { return p_.forces; }
  ArmType arm() const override { return p_.spec.arm; }
  const RobotDescription& robot() const override { return p_.robot; }
  SimTK::MobilizedBodyIndex ee_body() const override { return p_.ee_body; }
  const SimTK::Transform& ee_frame_on_body() const override { return p_.frames[p_.ee_frame].X_BF; }
  const Eigen::Isometry3d& ee_home_pose() const override { return X_G_ee_home_; }
  void add_frame(const std::string& name, SimTK::MobilizedBodyIndex body, const SimTK::Transform& X) override {
    p_.add_frame(name, body, X);
  }
  void add_joint(JointInfo joint, SimTK::MobilizedBodyIndex body) override {
    joint.index = static_cast<int>(p_.joints.size());
    joint.actuated = false;
    p_.joints.push_back(joint);
    p_.coordinate_body.push_back(body);
  }
  void add_scene_force(const SimTK::Force& force) override { p_.scene_forces.push_back(force); }
  void add_wrench_sensor(const std::string& name, bool at_end_effector, WrenchReader read) override {
    for (const auto& w : p_.sensors) require(w.name != name, "scene: wrench sensor \"" + name + "\" is used twice");
    p_.sensors.push_back({name, at_end_effector, std::move(read)});
  }
  void set_arm_target(const Eigen::Isometry3d& X_G_target, const Eigen::Isometry3d& X_ee_tool) override {
    require(!has_target, "scene: more than one element sets the arm's start (an arm target)");
    has_target = true;
    target = X_G_target;
    tool = X_ee_tool;
  }

  bool has_target = false;
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity(), tool = Eigen::Isometry3d::Identity();

 private:
  Plant::Impl& p_;
  Eigen::Isometry3d X_G_ee_home_;
};

void Plant::Impl::build_scene(const Eigen::Isometry3d& X_G_ee_home) {
  Builder builder(*this, X_G_ee_home);
  for (const auto& element : spec.scene.elements) {
    require(element != nullptr, "scene: an empty element");
    element->build(builder);
  }
  start_arm = home_configuration(spec.arm);
  if (!builder.has_target) return;
  const IkResult ik = solve_ik(robot, arm_facts(spec.arm).ee_link, builder.tool, builder.target, start_arm);
  if (!ik.converged) {
    throw InputError("scene: the arm cannot reach the pose a scene element needs at the start (inverse kinematics "
                     "from home: " + std::to_string(ik.position_error) + " m, " +
                     std::to_string(ik.orientation_error) + " rad off after " + std::to_string(ik.iterations) +
                     " iterations)");
  }
  start_arm = ik.q;
}

void Plant::Impl::add_scene_forces(const SimTK::State& s, SimTK::Vector& f,
                                   SimTK::Vector_<SimTK::SpatialVec>& body_forces) const {
  for (const SimTK::Force& force : scene_forces) {
    force.calcForceContribution(s, scene_body_forces, scene_particle_forces, scene_mobility_forces);
    f += scene_mobility_forces;
    body_forces += scene_body_forces;
  }
}

Plant::Impl::Impl(const PlantSpec& s)
    : spec(s), matter(system), forces(system), torques(forces, matter) {
  const ArmFacts facts = arm_facts(spec.arm);
  robot = load_urdf(urdf_path(spec.arm));
  n_arm = static_cast<int>(robot.bodies.size());
  const Eigen::VectorXd q_home = home_configuration(spec.arm);
  require(q_home.size() == n_arm, urdf_path(spec.arm) + ": expected " + std::to_string(q_home.size()) +
                                      " movable joints, found " + std::to_string(n_arm));

  // Arm bodies, in q order.
  std::vector<SimTK::MobilizedBodyIndex> body_index;
  for (const TreeBody& b : robot.bodies) {
    SimTK::MobilizedBody& parent =
        b.parent < 0 ? matter.updGround() : matter.updMobilizedBody(body_index[b.parent]);
    const SimTK::Body::Rigid body(mass_properties(b.mass, b.com, b.inertia_com));
    const SimTK::UnitVec3 axis(to_simtk(b.axis));
    if (b.type == JointType::kPrismatic) {
      const SimTK::Rotation R_JM(axis, SimTK::XAxis);  // Slider translates along x
      SimTK::MobilizedBody::Slider m(parent, to_simtk(b.X_parent_joint) * SimTK::Transform(R_JM), body,
                                     SimTK::Transform(R_JM));
      body_index.push_back(m.getMobilizedBodyIndex());
    } else {
      const SimTK::Rotation R_JM(axis, SimTK::ZAxis);  // Pin rotates about z
      SimTK::MobilizedBody::Pin m(parent, to_simtk(b.X_parent_joint) * SimTK::Transform(R_JM), body,
                                  SimTK::Transform(R_JM));
      body_index.push_back(m.getMobilizedBodyIndex());
    }
    JointInfo j;
    j.name = b.joint;
    j.type = to_string(b.type);
    j.index = static_cast<int>(joints.size());
    j.actuated = true;
    j.lower = b.lower;
    j.upper = b.upper;
    j.velocity_limit = b.velocity_limit;
    j.effort_limit = b.effort_limit;
    j.damping = b.damping;
    joints.push_back(j);
  }
  coordinate_body = body_index;
  for (const LinkFrame& l : robot.links) {
    add_frame(l.link, l.body < 0 ? SimTK::GroundIndex : body_index[l.body], to_simtk(l.X_body_link));
  }
  const int ee_link = robot.find_link(facts.ee_link);
  require(ee_link >= 0, urdf_path(spec.arm) + ": no end-effector link \"" + facts.ee_link + "\"");
  ee_frame = frame_by_name.at(facts.ee_link);
  ee_body = frames[ee_frame].body;
  const Eigen::Isometry3d X_G_ee_home = robot.link_pose(facts.ee_link, q_home);

  // Scene elements (scene.h), in scene order: their bodies, joints, force elements and sensors.
  build_scene(X_G_ee_home);

  // Scene: static boxes, frames on the ground at their centres (world-aligned).
  for (const BoxSpec& box : spec.scene.boxes) {
    require(!box.name.empty(), "scene boxes: every box needs a name");
    require(box.center.allFinite(), "scene box \"" + box.name + "\": center must be finite");
    require(box.size.allFinite() && (box.size.array() > 0.0).all(),
            "scene box \"" + box.name + "\": size must be three positive extents (m)");
    add_frame(box.name, SimTK::GroundIndex, SimTK::Transform(to_simtk(Eigen::Vector3d(box.center))));
  }

  nq = static_cast<int>(joints.size());
  damping = Eigen::VectorXd::Zero(nq);
  for (int i = 0; i < nq; ++i) {
    const bool on = joints[i].actuated ? spec.options.joint_damping : true;
    if (on && joints[i].damping > 0.0) damping[i] = joints[i].damping;
  }
  has_gravity = spec.options.gravity;
  if (has_gravity || damping.cwiseAbs().maxCoeff() > 0.0) {
    SimTK::Force::Custom(forces, new GravityAndDamping(matter, has_gravity, damping));
  }
  if (spec.options.weld_end_effector) {
    weld = SimTK::Constraint::Weld(matter.updGround(), to_simtk(X_G_ee_home), matter.updMobilizedBody(ee_body),
                                   frames[ee_frame].X_BF);
    welded = true;
  }
  require(std::isfinite(spec.options.integrator_accuracy) && spec.options.integrator_accuracy > 0.0 &&
              spec.options.integrator_accuracy < 1.0,
          "plant options: integrator_accuracy must be in (0, 1)");

  state = system.realizeTopology();
  system.realizeModel(state);
  zero_body_forces.resize(matter.getNumBodies());
  zero_body_forces.setToZero();
  mobility_scratch.resize(nq);
  for (int i = 0; i < nq; ++i) {
    const SimTK::MobilizedBody& m = matter.getMobilizedBody(coordinate_body[i]);
    if (int(m.getFirstQIndex(state)) != i || int(m.getFirstUIndex(state)) != i) {
      throw std::logic_error("Plant: Simbody coordinate order differs from the joint order");
    }
  }
  require(state.getNQ() == nq && state.getNU() == nq, "Plant: unexpected number of Simbody coordinates");
  const int nb = matter.getNumBodies();
  ancestor_or_self.assign(nb, std::vector<char>(nb, 0));
  for (int b = 0; b < nb; ++b) {
    // Simbody numbers a parent before its children, so walking up visits smaller indices only.
    for (SimTK::MobilizedBodyIndex a(b);;) {
      ancestor_or_self[a][b] = 1;
      if (a == SimTK::GroundIndex) break;
      a = matter.getMobilizedBody(a).getParentMobilizedBody().getMobilizedBodyIndex();
    }
  }
  for (int i = 0; i < nq; ++i) {
    const SimTK::MobilizedBody& m = matter.getMobilizedBody(coordinate_body[i]);
    if (m.getNumU(state) != 1) throw std::logic_error("Plant: every mobilizer with coordinates must be 1-DoF");
  }
  parent_body.assign(nb, -1);
  for (int b = 1; b < nb; ++b) {
    const SimTK::MobilizedBody& m = matter.getMobilizedBody(SimTK::MobilizedBodyIndex(b));
    parent_body[b] = m.getParentMobilizedBody().getMobilizedBodyIndex();
  }
  composite_inertia.resize(nb);
  composite_gravity.resize(nb);
  gravity_scratch.resize(nb);
  hinge.resize(6, nq);
  for (int i = 0; i < n_arm; ++i) state.updQ()[i] = start_arm[i];
  applied_torques = Eigen::VectorXd::Zero(n_arm);
  set_torques(state, applied_torques);

  require(std::isfinite(spec.options.fixed_step) && spec.options.fixed_step >= 0.0,
          "plant options: fixed_step must be finite and >= 0 s (0: error-controlled steps)");
  require(std::isfinite(spec.options.max_step) && spec.options.max_step >= 0.0,
          "plant options: max_step must be finite and >= 0 s (0: unbounded)");
  rule = explicit_rule(spec.options.integrator);
  if (rule.stages > 0) {
    require(spec.options.fixed_step > 0.0,
            "plant options: the explicit integrators (ExplicitHeun, ExplicitKutta3) need fixed_step > 0");
    require(!welded && matter.getNumConstraints() == 0 && state.getNZ() == 0,
            "plant options: the explicit integrators (ExplicitHeun, ExplicitKutta3) need a plant without "
            "constraints (weld_end_effector is false); use a Simbody integrator");
    kq.resize(nq, rule.stages);
    ku.resize(nq, rule.stages);
    q0.resize(nq);
    u0.resize(nq);
    return;
  }
  switch (spec.options.integrator) {
    case PlantOptions::Integrator::kExplicitHeun:
    case PlantOptions::Integrator::kExplicitKutta3:
      break;  // handled above
    case PlantOptions::Integrator::kRungeKuttaMerson:
      integrator = std::make_unique<SimTK::RungeKuttaMersonIntegrator>(system);
      break;
    case PlantOptions::Integrator::kRungeKutta3:
      integrator = std::make_unique<SimTK::RungeKutta3Integrator>(system);
      break;
    case PlantOptions::Integrator::kRungeKuttaFeldberg:
      integrator = std::make_unique<SimTK::RungeKuttaFeldbergIntegrator>(system);
      break;
    case PlantOptions::Integrator::kSemiExplicitEuler2:
      integrator = std::make_unique<SimTK::SemiExplicitEuler2Integrator>(system);
      break;
    case PlantOptions::Integrator::kVerlet:
      integrator = std::make_unique<SimTK::VerletIntegrator>(system);
      break;

  }
  require(integrator != nullptr, "plant options: unknown integrator");
  integrator->setAccuracy(spec.options.integrator_accuracy);
  if (spec.options.fixed_step > 0.0) {
    integrator->setFixedStepSize(spec.options.fixed_step);
  } else if (spec.options.max_step > 0.0) {
    integrator->setMaximumStepSize(spec.options.max_step);
  }
  integrator->setAllowInterpolation(false);  // stop exactly at every tick: zero-order hold needs it
}

void Plant::Impl::set_torques(SimTK::State& s, const Eigen::VectorXd& tau) {
  for (int i = 0; i < nq; ++i) mobility_scratch[i] = i < n_arm ? tau[i] : 0.0;
  torques.setAllMobilityForces(s, mobility_scratch);
}

void Plant::Impl::explicit_step(double h) {
  SimTK::State& s = state;
  const double t0 = s.getTime();
  for (int i = 0; i < nq; ++i) {
    q0[i] = s.getQ()[i];
    u0[i] = s.getU()[i];
  }
  for (int k = 0; k < rule.stages; ++k) {
    if (k > 0) {
      s.setTime(t0 + rule.c[k] * h);
      SimTK::Vector& q = s.updQ();
      for (int i = 0; i < nq; ++i) {
        double dq = 0.0;
        for (int j = 0; j < k; ++j) dq += rule.a[k][j] * kq(i, j);
        q[i] = q0[i] + h * dq;
      }
      SimTK::Vector& u = s.updU();
      for (int i = 0; i < nq; ++i) {
        double du = 0.0;
        for (int j = 0; j < k; ++j) du += rule.a[k][j] * ku(i, j);
        u[i] = u0[i] + h * du;
      }
    }
    // The first stage at the start of the step reuses whatever the plant's queries realized there already. A
    // failed realization leaves the plant at the start of the step.
    try {
      system.realize(s, SimTK::Stage::Acceleration);
    } catch (const SimTK::Exception::Base&) {
      s.setTime(t0);
      for (int i = 0; i < nq; ++i) {
        s.updQ()[i] = q0[i];
        s.updU()[i] = u0[i];
      }
      throw;
    }
    const SimTK::Vector& qdot = s.getQDot();
    const SimTK::Vector& udot = s.getUDot();
    for (int i = 0; i < nq; ++i) {
      kq(i, k) = qdot[i];
      ku(i, k) = udot[i];
    }
  }
  s.setTime(t0 + h);
  SimTK::Vector& q = s.updQ();
  for (int i = 0; i < nq; ++i) {
    double dq = 0.0;
    for (int j = 0; j < rule.stages; ++j) dq += rule.b[j] * kq(i, j);
    q[i] = q0[i] + h * dq;
  }
  SimTK::Vector& u = s.updU();
  for (int i = 0; i < nq; ++i) {
    double du = 0.0;
    for (int j = 0; j < rule.stages; ++j) du += rule.b[j] * ku(i, j);
    u[i] = u0[i] + h * du;
  }
  explicit_statistics.steps_taken += 1;
  explicit_statistics.steps_attempted += 1;
  explicit_statistics.realizations += rule.stages;
}

const NamedFrame& Plant::Impl::frame(const std::string& name) const {
  const auto it = frame_by_name.find(name);
  if (it == frame_by_name.end()) {
    std::vector<std::string> names;
    for (const auto& f : frames) names.push_back(f.name);
    throw InputError(unknown_name("body", name, names));
  }
  return frames[it->second];
}

Eigen::Isometry3d Plant::Impl::frame_pose(const NamedFrame& f) const {
  const SimTK::State& s = realized(SimTK::Stage::Position);
  return to_eigen(matter.getMobilizedBody(f.body).getBodyTransform(s) * f.X_BF);
}

Vector6d Plant::Impl::frame_velocity(const NamedFrame& f) const {
  const SimTK::State& s = realized(SimTK::Stage::Velocity);
  const SimTK::MobilizedBody& m = matter.getMobilizedBody(f.body);
  return spatial_to_eigen(m.getBodyAngularVelocity(s), m.findStationVelocityInGround(s, f.X_BF.p()));
}

Eigen::MatrixXd Plant::Impl::frame_jacobian(const NamedFrame& f) const {
  if (f.body == SimTK::GroundIndex) return Eigen::MatrixXd::Zero(6, nq);
  const SimTK::State& s = realized(SimTK::Stage::Position);
  SimTK::Matrix J;
  matter.calcFrameJacobian(s, f.body, f.X_BF.p(), J);
  return to_eigen(J);
}

Vector6d Plant::Impl::weld_reaction() const {
  if (!welded) return Vector6d::Zero();
  const SimTK::State& s = realized(SimTK::Stage::Acceleration);
  SimTK::Vector_<SimTK::SpatialVec> body_forces;
  SimTK::Vector mobility_forces;
  weld.getConstraintForcesAsVectors(s, body_forces, mobility_forces);
  for (int c = 0; c < weld.getNumConstrainedBodies(); ++c) {
    const SimTK::MobilizedBody& m = weld.getMobilizedBodyFromConstrainedBody(SimTK::ConstrainedBodyIndex(c));
    if (m.getMobilizedBodyIndex() != ee_body) continue;
    // Constraint forces carry the opposite sign of applied ones: body_forces[c] is minus what the weld applies
    // to the arm, i.e. what the arm applies to the weld, at the body origin in Ground. Shift it to the EE origin.
    const SimTK::Vec3 torque_Bo = body_forces[c][0];
    const SimTK::Vec3 force = body_forces[c][1];
    const SimTK::Vec3 p_Bo = m.getBodyOriginLocation(s);
    const SimTK::Vec3 p_ee = m.findStationLocationInGround(s, frames[ee_frame].X_BF.p());
    return spatial_to_eigen(torque_Bo + SimTK::cross(p_Bo - p_ee, force), force);
  }
  throw std::logic_error("Plant: weld constraint does not act on the end-effector body");
}

// ---------------------------------------------------------------------------------------------------------------

Plant::Plant(const PlantSpec& spec) : impl_(std::make_unique<Impl>(spec)) {}
Plant::~Plant() = default;

std::unique_ptr<Plant> Plant::clone() const {
  auto copy = std::make_unique<Plant>(impl_->spec);
  SimTK::State& s = copy->impl_->state;
  const SimTK::State& mine = impl_->current();
  s.setTime(mine.getTime());
  s.updQ() = mine.getQ();
  s.updU() = mine.getU();
  s.updZ() = mine.getZ();
  copy->impl_->applied_torques = impl_->applied_torques;
  copy->impl_->set_torques(s, impl_->applied_torques);
  return copy;
}

const PlantSpec& Plant::spec() const { return impl_->spec; }
int Plant::nq() const { return impl_->nq; }
int Plant::n_arm() const { return impl_->n_arm; }
const std::vector<JointInfo>& Plant::joints() const { return impl_->joints; }

int Plant::joint_index(const std::string& name) const {
  std::vector<std::string> names;
  for (const JointInfo& j : impl_->joints) {
    if (j.name == name) return j.index;
    names.push_back(j.name);
  }
  throw InputError(unknown_name("joint", name, names));
}

std::vector<std::string> Plant::body_names() const {
  std::vector<std::string> names;
  for (const NamedFrame& f : impl_->frames) names.push_back(f.name);
  return names;
}

Eigen::VectorXd Plant::effort_limits() const {
  Eigen::VectorXd e(impl_->n_arm);
  for (int i = 0; i < impl_->n_arm; ++i) e[i] = impl_->joints[i].effort_limit;
  return e;
}

Eigen::VectorXd Plant::start_arm_configuration() const { return impl_->start_arm; }

std::vector<std::string> Plant::wrench_sensor_names() const {
  std::vector<std::string> names;
  for (const Impl::WrenchSensor& w : impl_->sensors) names.push_back(w.name);
  return names;
}

Vector6d Plant::wrench(const std::string& sensor) const {
  for (const Impl::WrenchSensor& w : impl_->sensors)
    if (w.name == sensor) return impl_->sensor_wrench(w);
  throw InputError(unknown_name("wrench sensor", sensor, wrench_sensor_names()));
}

std::string Plant::ee_frame_name() const { return impl_->frames[impl_->ee_frame].name; }

double Plant::time() const { return impl_->current().getTime(); }

void Plant::set_time(double t) {
  require(std::isfinite(t), "Plant::set_time: t must be finite");
  impl_->modifiable().setTime(t);
}

Eigen::VectorXd Plant::q() const { return to_eigen(impl_->current().getQ()); }
Eigen::VectorXd Plant::qdot() const { return to_eigen(impl_->current().getU()); }

void Plant::set_q(const Eigen::VectorXd& q) {
  require(q.size() == impl_->nq, "Plant::set_q: expected " + std::to_string(impl_->nq) + " positions, got " +
                                     std::to_string(q.size()));
  require_finite(q, "Plant::set_q");
  SimTK::State& s = impl_->modifiable();
  for (int i = 0; i < impl_->nq; ++i) s.updQ()[i] = q[i];
}

void Plant::set_qdot(const Eigen::VectorXd& qdot) {
  require(qdot.size() == impl_->nq, "Plant::set_qdot: expected " + std::to_string(impl_->nq) +
                                        " velocities, got " + std::to_string(qdot.size()));
  require_finite(qdot, "Plant::set_qdot");
  SimTK::State& s = impl_->modifiable();
  for (int i = 0; i < impl_->nq; ++i) s.updU()[i] = qdot[i];
}

Eigen::VectorXd Plant::applied_torques() const { return impl_->applied_torques; }

void Plant::set_applied_torques(const Eigen::VectorXd& tau) {
  require(tau.size() == impl_->n_arm, "Plant::set_applied_torques: expected " + std::to_string(impl_->n_arm) +
                                          " torques, got " + std::to_string(tau.size()));
  require_finite(tau, "Plant::set_applied_torques");
  impl_->applied_torques = tau;
  impl_->set_torques(impl_->integrator_live ? impl_->integrator->updAdvancedState() : impl_->state, tau);
}

Eigen::MatrixXd Plant::mass_matrix() const {
  const SimTK::State& s = impl_->realized(SimTK::Stage::Position);
  SimTK::Matrix M;
  impl_->matter.calcM(s, M);
  return to_eigen(M);
}

Eigen::VectorXd Plant::bias_forces() const {
  const SimTK::State& s = impl_->realized(SimTK::Stage::Velocity);
  SimTK::Vector residual;
  // M * 0 + C(q, u) - J^T F_gravity: the generalized force that gives zero acceleration, minus any actuation.
  impl_->matter.calcResidualForceIgnoringConstraints(s, SimTK::Vector(), impl_->gravity_body_forces(s),
                                                     SimTK::Vector(), residual);
  return to_eigen(residual);
}

Eigen::VectorXd Plant::gravity_forces() const {
  if (!impl_->has_gravity) return Eigen::VectorXd::Zero(impl_->nq);
  const SimTK::State& s = impl_->realized(SimTK::Stage::Position);
  SimTK::Vector f;
  impl_->matter.multiplyBySystemJacobianTranspose(s, impl_->gravity_body_forces(s), f);
  return -to_eigen(f);
}

Eigen::VectorXd Plant::forward_dynamics(const Eigen::VectorXd& tau) const {
  require(tau.size() == impl_->n_arm, "Plant::forward_dynamics: expected " + std::to_string(impl_->n_arm) +
                                          " torques, got " + std::to_string(tau.size()));
  require_finite(tau, "Plant::forward_dynamics");
  const SimTK::State& s = impl_->realized(SimTK::Stage::Dynamics);
  SimTK::Vector f(impl_->nq);
  const SimTK::Vector& u = s.getU();
  for (int i = 0; i < impl_->nq; ++i) f[i] = (i < impl_->n_arm ? tau[i] : 0.0) - impl_->damping[i] * u[i];
  SimTK::Vector udot;
  SimTK::Vector_<SimTK::SpatialVec> A_GB;
  if (impl_->scene_forces.empty()) {
    impl_->matter.calcAcceleration(s, f, impl_->gravity_body_forces(s), udot, A_GB);
  } else {
    SimTK::Vector_<SimTK::SpatialVec> body_forces = impl_->gravity_body_forces(s);
    impl_->add_scene_forces(s, f, body_forces);
    impl_->matter.calcAcceleration(s, f, body_forces, udot, A_GB);
  }
  return to_eigen(udot);
}

Vector6d Plant::ee_pose() const { return pose_from_transform(impl_->frame_pose(impl_->frames[impl_->ee_frame])); }
Vector6d Plant::ee_twist() const { return impl_->frame_velocity(impl_->frames[impl_->ee_frame]); }
Eigen::MatrixXd Plant::ee_jacobian() const { return impl_->frame_jacobian(impl_->frames[impl_->ee_frame]); }
Vector6d Plant::body_pose(const std::string& body) const {
  return pose_from_transform(impl_->frame_pose(impl_->frame(body)));
}
Vector6d Plant::body_velocity(const std::string& body) const { return impl_->frame_velocity(impl_->frame(body)); }
Eigen::MatrixXd Plant::body_jacobian(const std::string& body) const {
  return impl_->frame_jacobian(impl_->frame(body));
}

Measurements Plant::measurements() const {
  Measurements m;
  measurements(m);
  return m;
}

void Plant::measurements(Measurements& m) const {
  const Impl& p = *impl_;
  const SimTK::State& s = p.realized(SimTK::Stage::Velocity);
  m.time = s.getTime();
  const SimTK::Vector& q = s.getQ();
  const SimTK::Vector& u = s.getU();
  m.arm_position.resize(p.n_arm);
  m.arm_velocity.resize(p.n_arm);
  for (int i = 0; i < p.n_arm; ++i) {
    m.arm_position[i] = q[i];
    m.arm_velocity[i] = u[i];
  }
  // Reuse the map nodes of a previous call on this plant; keys of anything else (a default-constructed bundle,
  // another plant's) are dropped, so the maps always hold exactly this plant's joints and bodies.
  for (int pass = 0; pass < 2; ++pass) {
    for (const JointInfo& j : p.joints) {
      Measurements::JointState& js = m.joint_states[j.name];
      js.positions.resize(1);
      js.velocities.resize(1);
      js.positions[0] = q[j.index];
      js.velocities[0] = u[j.index];
    }
    if (m.joint_states.size() == p.joints.size()) break;
    m.joint_states.clear();
  }
  if (m.body_poses.size() != p.frames.size() || m.body_velocities.size() != p.frames.size()) {
    m.body_poses.clear();
    m.body_velocities.clear();
  }
  for (int k = 0; k < static_cast<int>(p.frames.size()); ++k) {
    const NamedFrame& f = p.frames[k];
    // One read of the body's transform and spatial velocity; the frame origin moves with v + w x (R p).
    const SimTK::MobilizedBody& b = p.matter.getMobilizedBody(f.body);
    const SimTK::Transform& X = b.getBodyTransform(s);
    const SimTK::SpatialVec& V = b.getBodyVelocity(s);
    const Vector6d pose = pose_from_transform(to_eigen(X * f.X_BF));
    const Vector6d twist = spatial_to_eigen(V[0], V[1] + SimTK::cross(V[0], X.R() * f.X_BF.p()));
    m.body_poses[f.name] = pose;
    m.body_velocities[f.name] = twist;
    if (k == p.ee_frame) {
      m.ee_pose = pose;
      m.ee_twist = twist;
    }
  }
  if (m.body_poses.size() != p.frames.size() || m.body_velocities.size() != p.frames.size()) {
    m.body_poses.clear();  // stale keys of the same count: rebuild once
    m.body_velocities.clear();
    measurements(m);
    return;
  }
  m.ee_wrench = -p.weld_reaction();
  for (const Impl::WrenchSensor& w : p.sensors)
    if (w.at_end_effector) m.ee_wrench += w.read(s);
}

double Plant::kinetic_energy() const {
  return impl_->system.calcKineticEnergy(impl_->realized(SimTK::Stage::Velocity));
}

double Plant::potential_energy() const {
  return impl_->system.calcPotentialEnergy(impl_->realized(SimTK::Stage::Dynamics));
}

void Plant::advance(const Eigen::VectorXd& tau, double t_end) {
  Impl& p = *impl_;
  // Messages are built only on failure (this runs once per control tick).
  if (tau.size() != p.n_arm) {
    throw InputError("Plant::advance: expected " + std::to_string(p.n_arm) + " torques, got " +
                     std::to_string(tau.size()));
  }
  require_finite(tau, "Plant::advance");
  if (!(std::isfinite(t_end) && t_end >= time())) {
    throw InputError("Plant::advance: t_end (" + std::to_string(t_end) + ") must be finite and not before time() (" +
                     std::to_string(time()) + ")");
  }
  p.applied_torques = tau;
  if (p.rule.stages > 0) {
    // Steps of exactly fixed_step; the last one of the interval is shortened (or lengthened by round-off of the
    // tick times, up to 1e-9 of a step) to end exactly at t_end.
    p.set_torques(p.state, tau);
    const double h = p.spec.options.fixed_step;
    try {
      while (p.state.getTime() < t_end) {
        const double remaining = t_end - p.state.getTime();
        if (remaining <= h * (1.0 + 1e-9)) {
          p.explicit_step(remaining);
          p.state.setTime(t_end);
        } else {
          p.explicit_step(h);
        }
      }
    } catch (const SimTK::Exception::Base& e) {
      throw NumericalError(std::string("Plant::advance: realization failed at t = ") +
                           std::to_string(p.state.getTime()) + ": " + e.what());
    }
    return;
  }
  try {
    if (!p.integrator_live) {
      p.set_torques(p.state, tau);
      if (p.integrator_initialized) {  // Simbody's counters are defined only after an initialize()
        p.past_statistics.steps_taken += p.integrator->getNumStepsTaken();
        p.past_statistics.steps_attempted += p.integrator->getNumStepsAttempted();
        p.past_statistics.realizations += p.integrator->getNumRealizations();
      }
      p.integrator->initialize(p.state);
      p.integrator_initialized = true;
      p.integrator_live = true;
    } else {
      // Changing a discrete variable invalidates the Dynamics stage; the next step re-realizes from there.
      p.set_torques(p.integrator->updAdvancedState(), tau);
    }
    // The first stepTo after initialize() returns at the start of the interval without advancing (PITFALLS.md).
    for (int calls = 0; p.integrator->getTime() < t_end; ++calls) {
      if (calls > 1000000) throw NumericalError("Plant::advance: integrator made no progress");
      p.integrator->stepTo(t_end);
    }
  } catch (const SimTK::Exception::Base& e) {
    p.state = p.integrator->getState();
    p.integrator_live = false;
    throw NumericalError(std::string("Plant::advance: Simbody integrator failed at t = ") +
                         std::to_string(p.state.getTime()) + ": " + e.what());
  }
}

Vector6d Plant::weld_reaction() const { return impl_->weld_reaction(); }

IntegratorStatistics Plant::integrator_statistics() const {
  IntegratorStatistics s = impl_->past_statistics;
  s.steps_taken += impl_->explicit_statistics.steps_taken;
  s.steps_attempted += impl_->explicit_statistics.steps_attempted;
  s.realizations += impl_->explicit_statistics.realizations;
  if (!impl_->integrator_initialized) return s;
  s.steps_taken += impl_->integrator->getNumStepsTaken();
  s.steps_attempted += impl_->integrator->getNumStepsAttempted();
  s.realizations += impl_->integrator->getNumRealizations();
  return s;
}

void Plant::set_state(const Eigen::VectorXd& q, const Eigen::VectorXd& qdot) {
  Impl& p = *impl_;
  if (q.size() != p.nq || qdot.size() != p.nq) {  // messages built only on failure: once per control tick
    throw InputError("Plant::set_state: expected " + std::to_string(p.nq) + " positions and velocities, got " +
                     std::to_string(q.size()) + " and " + std::to_string(qdot.size()));
  }
  require_finite(q, "Plant::set_state (q)");
  require_finite(qdot, "Plant::set_state (qdot)");
  SimTK::State& s = p.modifiable();
  SimTK::Vector& sq = s.updQ();
  for (int i = 0; i < p.nq; ++i) sq[i] = q[i];
  SimTK::Vector& su = s.updU();
  for (int i = 0; i < p.nq; ++i) su[i] = qdot[i];
}

void Plant::evaluate_dynamics(DynamicsTerms& out, const std::string& body) const {
  const Impl& p = *impl_;
  const NamedFrame& f = body.empty() ? p.frames[p.ee_frame] : p.frame(body);
  const int n = p.nq;
  const SimTK::State& s = p.realized(SimTK::Stage::Velocity);
  // Simbody's own scratch lives in per-call locals; the Eigen outputs are sized once.
  out.M.resize(n, n);
  out.bias.resize(n);
  out.gravity.resize(n);
  out.J.resize(6, n);
  // Mass matrix by composite bodies, from Simbody's body transforms, mass properties and hinge columns (Position
  // stage): spatial quantities about the ground origin in Ground, [angular; linear]. Body b's spatial inertia is
  // [Ic - m [c]x^2, m [c]x; -m [c]x, m 1] (central inertia Ic, mass centre c); the composite one of b sums b's
  // subtree; coordinate i moves body b_i with hinge column S_i = [w; v - w x o_b] (Simbody's H column about b's
  // origin o_b shifted to the ground origin), and M_ij = S_i' Ic_j S_j when b_i is an ancestor of (or is) b_j,
  // zero when neither body is an ancestor of the other. Equal to calcM to round-off, at a fraction of its cost.
  // Gravity the same way: body b feels [c x m g; m g] about the ground origin; gravity_i = -S_i' (sum over b_i's
  // subtree), which equals -J' F_gravity (gravity_forces()); the per-body forces at the body origins feed the
  // residual (bias), equal to gravity_body_forces_into().
  const int nb = p.matter.getNumBodies();
  const Eigen::Vector3d g_vec(0.0, 0.0, p.has_gravity ? -kGravity : 0.0);
  p.gravity_scratch[0] = SimTK::SpatialVec(SimTK::Vec3(0), SimTK::Vec3(0));
  p.composite_gravity[0].setZero();
  for (int b = 1; b < nb; ++b) {
    const SimTK::MobilizedBody& m = p.matter.getMobilizedBody(SimTK::MobilizedBodyIndex(b));
    const SimTK::MassProperties& mp = m.getBodyMassProperties(s);
    const SimTK::Transform& X = m.getBodyTransform(s);
    const double mass = mp.getMass();
    const Eigen::Vector3d c = to_eigen(X * mp.getMassCenter());
    const SimTK::Mat33 Ic_G = X.R() * mp.calcCentralInertia().toMat33() * ~X.R();
    Eigen::Matrix3d Ic;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) Ic(i, j) = Ic_G(i, j);
    Eigen::Matrix3d cx;
    cx << 0.0, -c[2], c[1], c[2], 0.0, -c[0], -c[1], c[0], 0.0;
    Eigen::Matrix<double, 6, 6>& I = p.composite_inertia[b];
    I.topLeftCorner<3, 3>() = Ic - mass * cx * cx;
    I.topRightCorner<3, 3>() = mass * cx;
    I.bottomLeftCorner<3, 3>() = -mass * cx;
    I.bottomRightCorner<3, 3>() = mass * Eigen::Matrix3d::Identity();
    const Eigen::Vector3d fg = mass * g_vec;
    p.composite_gravity[b] << c.cross(fg), fg;
    p.gravity_scratch[b] = SimTK::SpatialVec(SimTK::cross(X.R() * mp.getMassCenter(), to_simtk(fg)), to_simtk(fg));
  }
  for (int b = nb - 1; b > 1; --b) {
    const int parent = p.parent_body[b];
    if (parent > 0) {
      p.composite_inertia[parent] += p.composite_inertia[b];
      p.composite_gravity[parent] += p.composite_gravity[b];
    }
  }
  for (int i = 0; i < n; ++i) {
    const SimTK::MobilizedBody& m = p.matter.getMobilizedBody(p.coordinate_body[i]);
    const SimTK::SpatialVec H = m.getHCol(s, SimTK::MobilizerUIndex(0));
    const SimTK::Vec3 v0 = H[1] - SimTK::cross(H[0], m.getBodyOriginLocation(s));
    for (int k = 0; k < 3; ++k) {
      p.hinge(k, i) = H[0][k];
      p.hinge(3 + k, i) = v0[k];
    }
  }
  for (int j = 0; j < n; ++j) {
    const int bj = p.coordinate_body[j];
    const Vector6d F = p.composite_inertia[bj] * p.hinge.col(j);  // the force of moving b_j's subtree by u_j
    for (int i = 0; i <= j; ++i) {
      const int bi = p.coordinate_body[i];
      double mij = 0.0;
      if (p.ancestor_or_self[bi][bj]) {
        mij = p.hinge.col(i).dot(F);
      } else if (p.ancestor_or_self[bj][bi]) {
        mij = p.hinge.col(j).dot(p.composite_inertia[bi] * p.hinge.col(i));
      }
      out.M(i, j) = mij;
      out.M(j, i) = mij;
    }
  }
  for (int i = 0; i < n; ++i) out.gravity[i] = -p.hinge.col(i).dot(p.composite_gravity[p.coordinate_body[i]]);
  SimTK::Vector residual;
  p.matter.calcResidualForceIgnoringConstraints(s, SimTK::Vector(), p.gravity_scratch, SimTK::Vector(), residual);
  for (int i = 0; i < n; ++i) out.bias[i] = residual[i];
  if (f.body == SimTK::GroundIndex) {
    out.J.setZero();
    out.pose = pose_from_transform(to_eigen(f.X_BF));
    out.twist.setZero();
    out.jdot_qdot.setZero();
    return;
  }
  // The frame Jacobian from the same hinge columns: coordinate j moves the frame origin p iff b_j is an ancestor
  // of (or is) the frame's body, with angular velocity w_j and linear velocity v_j + w_j x p. Equal to
  // calcFrameJacobian to round-off.
  const SimTK::MobilizedBody& m = p.matter.getMobilizedBody(f.body);
  const Eigen::Vector3d origin = to_eigen(m.findStationLocationInGround(s, f.X_BF.p()));
  for (int j = 0; j < n; ++j) {
    if (p.ancestor_or_self[p.coordinate_body[j]][f.body]) {
      const Eigen::Vector3d w = p.hinge.col(j).head<3>();
      out.J.col(j).head<3>() = w;
      out.J.col(j).tail<3>() = p.hinge.col(j).tail<3>() + w.cross(origin);
    } else {
      out.J.col(j).setZero();
    }
  }
  out.pose = pose_from_transform(to_eigen(m.getBodyTransform(s) * f.X_BF));
  out.twist = spatial_to_eigen(m.getBodyAngularVelocity(s), m.findStationVelocityInGround(s, f.X_BF.p()));
  const SimTK::SpatialVec jdu = p.matter.calcBiasForFrameJacobian(s, f.body, f.X_BF.p());
  out.jdot_qdot = spatial_to_eigen(jdu[0], jdu[1]);
}

}  // namespace mcv::models
