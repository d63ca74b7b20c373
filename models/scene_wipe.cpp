// The wiping board (scene.h, issue 11): its parameters, checks, the contact force model, and its Simbody build (a
// board frame on Ground, the eraser's tip frame on the end effector, the contact as a Force::Custom and its wrench
// sensor). -UNDEBUG, C++17 (PITFALLS.md).

#include <cmath>

#include "core/format.h"
#include "models/scene_builder.h"

namespace mcv::models {
namespace {

// The Gen3's base and first link stand inside a cylinder of this radius about the world z axis up to
// kBaseHeight (robots-and-scenes.md: Actuator1 sits 0.156 m above the base; the links are ~0.05 m in radius).
constexpr double kBaseRadius = 0.08, kBaseHeight = 0.15;  // m

// The contact on the end effector: ContactModel::force at the eraser's tip, applied there.
class EraserContact : public SimTK::Force::Custom::Implementation {
 public:
  EraserContact(const SimTK::MobilizedBody& ee, SimTK::Vec3 tip_on_body, WipeSpec spec)
      : ee_(ee), tip_(tip_on_body), spec_(std::move(spec)) {}

  // The force on the eraser at state s (world) and the tip's world position.
  Eigen::Vector3d force(const SimTK::State& s, SimTK::Vec3& tip_in_ground) const {
    tip_in_ground = ee_.findStationLocationInGround(s, tip_);
    const Eigen::Vector3d p = to_eigen(tip_in_ground);
    if (!spec_.over_board(p)) return Eigen::Vector3d::Zero();
    const Eigen::Vector3d v = to_eigen(ee_.findStationVelocityInGround(s, tip_));
    return spec_.contact.force(spec_.board_height - p.z(), v);
  }

  void calcForce(const SimTK::State& s, SimTK::Vector_<SimTK::SpatialVec>& body_forces,
                 SimTK::Vector_<SimTK::Vec3>&, SimTK::Vector&) const override {
    SimTK::Vec3 at;
    const Eigen::Vector3d f = force(s, at);
    if (f.isZero(0.0)) return;
    ee_.applyForceToBodyPoint(s, tip_, to_simtk(f), body_forces);
  }
  // The spring's energy (the damper and friction dissipate; the clipping at 0 only removes a pull).
  SimTK::Real calcPotentialEnergy(const SimTK::State& s) const override {
    const Eigen::Vector3d p = to_eigen(ee_.findStationLocationInGround(s, tip_));
    const double d = spec_.board_height - p.z();
    return spec_.over_board(p) && d > 0.0 ? 0.5 * spec_.contact.stiffness * d * d : 0.0;
  }

 private:
  const SimTK::MobilizedBody& ee_;
  SimTK::Vec3 tip_;
  WipeSpec spec_;
};

}  // namespace

Eigen::Vector3d ContactModel::force(double depth, const Eigen::Vector3d& v) const {
  if (!(depth > 0.0)) return Eigen::Vector3d::Zero();
  const double fn = std::max(0.0, stiffness * depth - damping * v.z());
  Eigen::Vector3d f(0.0, 0.0, fn);
  const double slip = std::hypot(v.x(), v.y());
  if (slip > 0.0) {
    const double ft = friction * fn * std::tanh(slip / slip_velocity);
    f.x() = -ft * v.x() / slip;
    f.y() = -ft * v.y() / slip;
  }
  return f;
}

const SceneElementKind& WipeSpec::kind_info() {
  static const SceneElementKind kind = [] {
    using W = WipeSpec;
    SceneElementKind k;
    k.name = "wipe";
    k.doc = "a horizontal board with a strip of marks and an eraser on the end effector in compliant contact";
    constexpr double inf = INFINITY;
    auto contact = [](std::string key, double ContactModel::*field, std::string unit, std::string doc, double upper,
                      bool open) {
      return scene_number_via(
          std::move(key), [field](const SceneElement& e) { return static_cast<const W&>(e).contact.*field; },
          [field](SceneElement& e, double v) { static_cast<W&>(e).contact.*field = v; }, std::move(unit),
          std::move(doc), 0.0, upper, open);
    };
    auto coordinate = [](std::string key, double W::*field, std::string doc) {
      return scene_number<W>(std::move(key), field, "m", std::move(doc), -2.0, 2.0);
    };
    auto length = [](std::string key, double W::*field, std::string doc) {
      return scene_number<W>(std::move(key), field, "m", std::move(doc), 0.0, 3.0, true);
    };
    k.parameters = {
        coordinate("board_x", &W::board_x, "board centre, world x"),
        coordinate("board_y", &W::board_y, "board centre, world y"),
        coordinate("board_height", &W::board_height, "world z of the board's top face"),
        length("board_length", &W::board_length, "board side along x"),
        length("board_width", &W::board_width, "board side along y"),
        length("board_thickness", &W::board_thickness, "board slab"),
        contact("contact_stiffness", &ContactModel::stiffness, "N/m", "normal spring of the contact", inf, true),
        contact("contact_damping", &ContactModel::damping, "N s/m", "normal damper of the contact", inf, false),
        contact("friction", &ContactModel::friction, "", "Coulomb friction coefficient", 5.0, false),
        contact("slip_velocity", &ContactModel::slip_velocity, "m/s", "friction regularisation speed", inf, true),
        scene_number<W>("eraser_offset", &W::eraser_offset, "m", "eraser tip along the approach axis", 0.0, 0.5),
        scene_number<W>("eraser_radius", &W::eraser_radius, "m", "radius of the erasing disc", 0.0, 0.2, true),
        scene_number<W>("erase_force", &W::erase_force, "N", "normal force that erases a cell", 0.0, inf, true),
        coordinate("marks_x", &W::marks_x, "centre line of the strip of marks, world x"),
        coordinate("marks_y_start", &W::marks_y_start, "strip start, world y (the eraser starts above it)"),
        coordinate("marks_y_end", &W::marks_y_end, "strip end, world y"),
        length("marks_width", &W::marks_width, "strip width along x"),
        length("cell_size", &W::cell_size, "side of a mark cell"),
        scene_number<W>("start_gap", &W::start_gap, "m", "eraser tip above the board at the start", 0.0, 0.5),
    };
    k.make = [] { return std::make_shared<W>(); };
    return k;
  }();
  return kind;
}

SceneFieldProblem WipeSpec::check_fields() const {
  const double x0 = board_x - board_length / 2, x1 = board_x + board_length / 2;
  const double y0 = board_y - board_width / 2, y1 = board_y + board_width / 2;
  const std::string board = "[" + format_number(x0) + ", " + format_number(x1) + "] x [" + format_number(y0) +
                            ", " + format_number(y1) + "] m";
  if (marks_x - marks_width / 2 < x0 || marks_x + marks_width / 2 > x1)
    return {"marks_x", "expected the strip of marks on the board " + board};
  for (const char* key : {"marks_y_start", "marks_y_end"}) {
    const double y = std::string(key) == "marks_y_start" ? marks_y_start : marks_y_end;
    if (y < y0 || y > y1) return {key, "expected the strip of marks on the board " + board};
  }
  if (std::abs(marks_y_end - marks_y_start) < cell_size)
    return {"marks_y_end", "expected the strip at least one cell_size long"};
  if (cell_size > marks_width) return {"cell_size", "expected at most marks_width"};
  // The board against the arm's base: the closest point of the board's outline to the z axis.
  const double cx = std::clamp(0.0, x0, x1), cy = std::clamp(0.0, y0, y1);
  if (std::hypot(cx, cy) < kBaseRadius && board_height > -board_thickness && board_height - board_thickness < kBaseHeight)
    return {"board_x", "expected the board clear of the arm's base (a cylinder of radius " +
                           format_number(kBaseRadius) + " m about the z axis up to z = " +
                           format_number(kBaseHeight) + " m): the board " + board + " intersects it"};
  return {};
}

Eigen::Matrix3d WipeSpec::eraser_orientation() const {
  // As the pick-and-place grasp (scene_pick_place.cpp): approach along world -z, x along +y, y along +x.
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d::UnitY();
  R.col(1) = Eigen::Vector3d::UnitX();
  R.col(2) = -Eigen::Vector3d::UnitZ();
  return R;
}

Eigen::Isometry3d WipeSpec::start_pose() const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = eraser_orientation();
  X.translation() = Eigen::Vector3d(marks_x, marks_y_start, board_height + start_gap);
  return X;
}

std::vector<Eigen::Vector2d> WipeSpec::mark_cells() const {
  const int along = std::max(1, static_cast<int>(std::floor(std::abs(marks_y_end - marks_y_start) / cell_size + 1e-9)));
  const int across = std::max(1, static_cast<int>(std::floor(marks_width / cell_size + 1e-9)));
  const double y_lo = std::min(marks_y_start, marks_y_end);
  const double y_pad = (std::abs(marks_y_end - marks_y_start) - along * cell_size) / 2;
  const double x_lo = marks_x - across * cell_size / 2;
  std::vector<Eigen::Vector2d> cells;
  for (int i = 0; i < along; ++i)
    for (int j = 0; j < across; ++j)
      cells.emplace_back(x_lo + (j + 0.5) * cell_size, y_lo + y_pad + (i + 0.5) * cell_size);
  return cells;
}

bool WipeSpec::over_board(const Eigen::Vector3d& p) const {
  return std::abs(p.x() - board_x) <= board_length / 2 && std::abs(p.y() - board_y) <= board_width / 2;
}

void WipeSpec::build(SceneBuilder& b) const {
  validate();
  SimTK::Transform X_G_board(to_simtk(Eigen::Vector3d(board_x, board_y, board_height)));
  b.add_frame("Board", SimTK::GroundIndex, X_G_board);
  Eigen::Isometry3d X_ee_tip = Eigen::Isometry3d::Identity();
  X_ee_tip.translation() = Eigen::Vector3d(0.0, 0.0, eraser_offset);
  const SimTK::Transform X_body_tip = b.ee_frame_on_body() * to_simtk(X_ee_tip);
  b.add_frame("Eraser", b.ee_body(), X_body_tip);
  const SimTK::MobilizedBody& ee = b.matter().getMobilizedBody(b.ee_body());
  auto* contact = new EraserContact(ee, X_body_tip.p(), *this);
  b.add_scene_force(SimTK::Force::Custom(b.forces(), contact));
  // What the board applies to the end effector, about its origin (world frame). The implementation is owned
  // by the force element, which the plant keeps for its lifetime.
  const SimTK::Vec3 p_ee_on_body = b.ee_frame_on_body().p();
  b.add_wrench_sensor("Contact", true, [contact, &ee, p_ee_on_body](const SimTK::State& s) {
    SimTK::Vec3 tip;
    const Eigen::Vector3d f = contact->force(s, tip);
    const Eigen::Vector3d r = to_eigen(tip - ee.findStationLocationInGround(s, p_ee_on_body));
    Vector6d w;
    w << r.cross(f), f;
    return w;
  });
  b.set_arm_target(start_pose(), X_ee_tip);
}

}  // namespace mcv::models
