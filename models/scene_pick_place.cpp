// The safe pick-and-place scene (scene.h, issue 10): its parameters, checks, collision obstacles, the carried
// cube, and its Simbody build (static frames on Ground only). -UNDEBUG, C++17 (PITFALLS.md).

#include <Eigen/SVD>

#include "core/format.h"
#include "models/scene_builder.h"

namespace mcv::models {
namespace {

// Relative size below which a cloud's third principal extent counts as flat (the exact test is CGAL's, in
// geometry/hull.cpp, when the hull is built; this one names the field at reading time).
constexpr double kFlatCloud = 1e-9;

// Whether the cloud spans a volume: the centred points' third singular value is not negligible against the
// first (four affinely independent points exist).
bool spans_volume(const PointCloud& cloud) {
  if (cloud.size() < 4) return false;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : cloud) mean += p;
  mean /= static_cast<double>(cloud.size());
  Eigen::MatrixXd A(cloud.size(), 3);
  for (std::size_t i = 0; i < cloud.size(); ++i) A.row(static_cast<Eigen::Index>(i)) = (cloud[i] - mean).transpose();
  const Eigen::Vector3d s = Eigen::JacobiSVD<Eigen::MatrixXd>(A).singularValues();
  return s[0] > 0.0 && s[2] > kFlatCloud * s[0];
}

SceneObstacle box(std::string name, std::string field, Eigen::Vector3d center, Eigen::Vector3d size, bool support) {
  SceneObstacle o;
  o.name = std::move(name);
  o.field = std::move(field);
  o.center = center;
  o.size = size;
  o.support = support;
  return o;
}

}  // namespace

const SceneElementKind& PickPlaceSpec::kind_info() {
  static const SceneElementKind kind = [] {
    using P = PickPlaceSpec;
    SceneElementKind k;
    k.name = "pick_and_place";
    k.doc = "a table, a goal box carrying a cube to pick, an obstacle box, point-cloud obstacles and a place position";
    constexpr double inf = INFINITY;
    auto length = [](std::string key, double P::*field, std::string doc) {
      return scene_number<P>(std::move(key), field, "m", std::move(doc), 0.0, 5.0, true);
    };
    auto coordinate = [](std::string key, double P::*field, std::string doc) {
      return scene_number<P>(std::move(key), field, "m", std::move(doc), -3.0, 3.0);
    };
    k.parameters = {
        coordinate("table_height", &P::table_height, "world z of the table's top (the arm stands on it)"),
        coordinate("table_x", &P::table_x, "table centre, world x"),
        coordinate("table_y", &P::table_y, "table centre, world y"),
        length("table_length", &P::table_length, "table side along x"),
        length("table_width", &P::table_width, "table side along y"),
        length("table_thickness", &P::table_thickness, "table slab"),
        coordinate("goal_x", &P::goal_x, "goal box centre, world x"),
        coordinate("goal_y", &P::goal_y, "goal box centre, world y"),
        length("goal_length", &P::goal_length, "goal box side along x"),
        length("goal_width", &P::goal_width, "goal box side along y"),
        length("goal_height", &P::goal_height, "goal box height (it stands on the table)"),
        coordinate("obstacle_x", &P::obstacle_x, "obstacle box centre, world x"),
        coordinate("obstacle_y", &P::obstacle_y, "obstacle box centre, world y"),
        length("obstacle_length", &P::obstacle_length, "obstacle box side along x"),
        length("obstacle_width", &P::obstacle_width, "obstacle box side along y"),
        length("obstacle_height", &P::obstacle_height, "obstacle box height (it stands on the table)"),
        length("cube_size", &P::cube_size, "side of the cube to carry"),
        coordinate("place_x", &P::place_x, "the cube's centre when placed on the table, world x"),
        coordinate("place_y", &P::place_y, "the cube's centre when placed on the table, world y"),
        scene_number<P>("grasp_offset", &P::grasp_offset, "m", "gripper frame along the approach axis", 0.0, 0.5),
        scene_number<P>("attach_position_tolerance", &P::attach_position_tolerance, "m",
                        "gripper within this of the grasp / place position to attach / detach", 0.0, inf, true),
        scene_number<P>("attach_orientation_tolerance", &P::attach_orientation_tolerance, "rad",
                        "and within this angle of its orientation", 0.0, M_PI, true),
        scene_number<P>("rest_speed", &P::rest_speed, "m/s", "and slower than this (nearly at rest)", 0.0, inf, true),
        scene_number<P>("rest_rate", &P::rest_rate, "rad/s", "and turning slower than this", 0.0, inf, true),
    };
    SceneCloudsParameter clouds;
    clouds.key = "obstacle_clouds";
    clouds.doc = "further obstacles as point clouds [[x, y, z], ...] (m, world), each the convex hull of its points";
    clouds.get = [](const SceneElement& e) -> const std::vector<PointCloud>& {
      return static_cast<const P&>(e).obstacle_clouds;
    };
    clouds.set = [](SceneElement& e, std::vector<PointCloud> v) { static_cast<P&>(e).obstacle_clouds = std::move(v); };
    k.clouds = {clouds};
    k.make = [] { return std::make_shared<P>(); };
    return k;
  }();
  return kind;
}

SceneFieldProblem PickPlaceSpec::check_fields() const {
  for (std::size_t i = 0; i < obstacle_clouds.size(); ++i) {
    const PointCloud& c = obstacle_clouds[i];
    const int at = static_cast<int>(i);
    if (c.size() < 4)
      return {"obstacle_clouds", "expected at least 4 affinely independent points, found " +
                                     std::to_string(c.size()) + " point(s)", at};
    for (const Eigen::Vector3d& p : c)
      if (!p.allFinite()) return {"obstacle_clouds", "expected finite coordinates", at};
    if (!spans_volume(c))
      return {"obstacle_clouds", "expected at least 4 affinely independent points (these lie on one plane or line)",
              at};
  }
  auto inside_table = [&](double x, double y, double hx, double hy) {
    return std::abs(x - table_x) + hx <= table_length / 2 && std::abs(y - table_y) + hy <= table_width / 2;
  };
  if (!inside_table(goal_x, goal_y, goal_length / 2, goal_width / 2))
    return {"goal_x", "expected the goal box to stand on the table (inside its " + format_number(table_length) +
                          " x " + format_number(table_width) + " m top)"};
  if (!inside_table(obstacle_x, obstacle_y, obstacle_length / 2, obstacle_width / 2))
    return {"obstacle_x", "expected the obstacle box to stand on the table"};
  if (!inside_table(place_x, place_y, cube_size / 2, cube_size / 2))
    return {"place_x", "expected the place position on the table"};
  return {};
}

std::vector<SceneObstacle> PickPlaceSpec::collision_obstacles() const {
  const std::string f = "scene.pick_and_place.";
  std::vector<SceneObstacle> out;
  SceneObstacle table = box("table", f + "table_height",
                            {table_x, table_y, table_height - table_thickness / 2},
                            {table_length, table_width, table_thickness}, true);
  table.mount = true;
  out.push_back(table);
  out.push_back(box("goal_box", f + "goal_x", {goal_x, goal_y, table_height + goal_height / 2},
                    {goal_length, goal_width, goal_height}, true));
  out.push_back(box("obstacle", f + "obstacle_x", {obstacle_x, obstacle_y, table_height + obstacle_height / 2},
                    {obstacle_length, obstacle_width, obstacle_height}, false));
  for (std::size_t i = 0; i < obstacle_clouds.size(); ++i) {
    SceneObstacle c;
    c.name = "obstacle_clouds[" + std::to_string(i) + "]";
    c.field = f + c.name;
    c.points = obstacle_clouds[i];
    out.push_back(c);
  }
  return out;
}

Eigen::Matrix3d PickPlaceSpec::grasp_orientation() const {
  // The home orientation rpy [pi/2, 0, pi/2] (approach along +x) turned by +pi/2 about world y: the approach (z)
  // axis along world -z, the end effector's x along world +y, its y along world +x.
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d::UnitY();
  R.col(1) = Eigen::Vector3d::UnitX();
  R.col(2) = -Eigen::Vector3d::UnitZ();
  return R;
}

Eigen::Isometry3d PickPlaceSpec::pick_pose() const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = grasp_orientation();
  X.translation() = Eigen::Vector3d(goal_x, goal_y, table_height + goal_height + cube_size / 2);
  return X;
}

Eigen::Isometry3d PickPlaceSpec::place_pose() const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = grasp_orientation();
  X.translation() = Eigen::Vector3d(place_x, place_y, table_height + cube_size / 2);
  return X;
}

std::optional<CarriedObject> PickPlaceSpec::carried_object() const {
  CarriedObject c;
  c.name = "cube";
  c.tool.translation() = Eigen::Vector3d(0.0, 0.0, grasp_offset);
  c.grasp = pick_pose();
  c.place = place_pose();
  // The cube (axis-aligned with the gripper) inside the capsule along its z axis: every point lies within
  // cube_size / sqrt(2) of the axis and within cube_size / 2 along it. (Not the circumscribed sphere: FCL 0.7's
  // sphere-box witness points are wrong in places, which breaks the distance's gradient.)
  c.half_length = cube_size / 2;
  c.bounding_radius = cube_size / std::sqrt(2.0);
  c.position_tolerance = attach_position_tolerance;
  c.orientation_tolerance = attach_orientation_tolerance;
  c.rest_speed = rest_speed;
  c.rest_rate = rest_rate;
  return c;
}

void PickPlaceSpec::build(SceneBuilder& b) const {
  validate();
  const std::vector<SceneObstacle> obstacles = collision_obstacles();
  b.add_frame("Table", SimTK::GroundIndex, SimTK::Transform(to_simtk(obstacles[0].center)));
  b.add_frame("GoalBox", SimTK::GroundIndex, SimTK::Transform(to_simtk(obstacles[1].center)));
  b.add_frame("Obstacle", SimTK::GroundIndex, SimTK::Transform(to_simtk(obstacles[2].center)));
  b.add_frame("PickPose", SimTK::GroundIndex, to_simtk(pick_pose()));
  b.add_frame("PlacePose", SimTK::GroundIndex, to_simtk(place_pose()));
}

}  // namespace mcv::models
