#pragma once
// A URDF robot as a kinematic tree of rigid bodies (plain Eigen; parsed with liburdfdom, no Simbody here).
//
// Every movable joint (revolute, continuous, prismatic) starts a body; links on fixed joints are merged into the
// body of their nearest movable ancestor: their frames become fixed frames on that body and their mass
// properties are added to it (parallel-axis theorem). Links fixed to the root are frames on the ground; the root
// link's own inertia is ignored (the base is welded to the world). Floating, planar and mimic joints are rejected.
//
// Conventions (URDF): a joint's origin is the child link frame's pose in the parent link frame at q = 0; the
// child then rotates by q about the joint axis (revolute, continuous) or translates by q along it (prismatic),
// the axis expressed in that joint frame. Inertia is about the centre of mass, in the inertial frame, which the
// loader re-expresses in the body frame.

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <cmath>
#include <string>
#include <vector>

namespace mcv::models {

enum class JointType { kRevolute, kContinuous, kPrismatic };
const char* to_string(JointType type);  // "revolute" | "continuous" | "prismatic"

// One body of the tree and the movable joint connecting it to its parent body.
struct TreeBody {
  std::string link;         // URDF link whose frame is this body's frame
  std::string joint;        // URDF name of the movable joint
  JointType type = JointType::kRevolute;
  int parent = -1;          // index into RobotDescription::bodies; -1 is the ground (root link)
  Eigen::Isometry3d X_parent_joint = Eigen::Isometry3d::Identity();  // joint frame in the parent BODY frame
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // unit, in the joint (= child body at q = 0) frame
  double lower = -INFINITY, upper = INFINITY;       // rad or m; infinite for continuous joints
  double velocity_limit = INFINITY, effort_limit = INFINITY;
  double damping = 0.0;     // URDF <dynamics damping>, N m s/rad or N s/m
  // Merged mass properties in the body frame: mass (kg), centre of mass (m), inertia about the COM (kg m^2).
  double mass = 0.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia_com = Eigen::Matrix3d::Zero();
};

// Where a URDF link lives: a fixed frame on a body (-1: the ground).
struct LinkFrame {
  std::string link;
  int body = -1;
  Eigen::Isometry3d X_body_link = Eigen::Isometry3d::Identity();
};

struct RobotDescription {
  std::string name;                 // <robot name=...>
  std::string root_link;
  std::vector<TreeBody> bodies;     // depth-first from the root: every parent precedes its children; q order
  std::vector<LinkFrame> links;     // every link, depth-first from the root (the root first)

  // Index into links; -1 when there is no such link.
  int find_link(const std::string& name) const;
  // Pose of a link in the world for joint positions q (bodies.size()), by plain forward kinematics.
  // Throws mcv::InputError for an unknown link or a wrong size of q.
  Eigen::Isometry3d link_pose(const std::string& link, const Eigen::VectorXd& q) const;
};

// Parses URDF text; `where` names the source in messages. Throws mcv::InputError for malformed XML, unsupported
// joint types, a movable link without positive mass, a zero joint axis, or bad limits.
RobotDescription parse_urdf(const std::string& xml, const std::string& where);
// Reads and parses a URDF file (InputError naming the path when unreadable).
RobotDescription load_urdf(const std::string& path);

// Mass properties of two rigid parts expressed in one frame, combined: masses add, the COM is the weighted mean,
// inertias about the combined COM by the parallel-axis theorem I + m (|d|^2 E - d d^T).
void merge_mass_properties(double& mass, Eigen::Vector3d& com, Eigen::Matrix3d& inertia_com, double other_mass,
                           const Eigen::Vector3d& other_com, const Eigen::Matrix3d& other_inertia_com);

}  // namespace mcv::models
