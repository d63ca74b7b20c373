#include "models/urdf_loader.h"

#include <urdf_parser/urdf_parser.h>

#include <functional>

#include "core/error.h"
#include "core/io.h"

namespace mcv::models {

namespace {

Eigen::Isometry3d to_isometry(const urdf::Pose& p) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return X;
}

// Mass properties of a link in its own link frame (COM inertia re-expressed from the inertial frame).
void link_mass_properties(const urdf::Link& link, double& mass, Eigen::Vector3d& com, Eigen::Matrix3d& inertia) {
  mass = 0.0;
  com.setZero();
  inertia.setZero();
  if (!link.inertial) return;
  const urdf::Inertial& in = *link.inertial;
  const Eigen::Isometry3d X = to_isometry(in.origin);
  Eigen::Matrix3d I;
  I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  mass = in.mass;
  com = X.translation();
  inertia = X.linear() * I * X.linear().transpose();
}

Eigen::Isometry3d joint_motion(const TreeBody& b, double q) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  if (b.type == JointType::kPrismatic) {
    X.translation() = q * b.axis;
  } else {
    X.linear() = Eigen::AngleAxisd(q, b.axis).toRotationMatrix();
  }
  return X;
}

}  // namespace

const char* to_string(JointType type) {
  switch (type) {
    case JointType::kRevolute: return "revolute";
    case JointType::kContinuous: return "continuous";
    case JointType::kPrismatic: return "prismatic";
  }
  return "?";
}

void merge_mass_properties(double& mass, Eigen::Vector3d& com, Eigen::Matrix3d& inertia_com, double other_mass,
                           const Eigen::Vector3d& other_com, const Eigen::Matrix3d& other_inertia_com) {
  const double m = mass + other_mass;
  if (m <= 0.0) return;
  const Eigen::Vector3d c = (mass * com + other_mass * other_com) / m;
  auto shifted = [&c](double mi, const Eigen::Vector3d& ci, const Eigen::Matrix3d& Ii) {
    const Eigen::Vector3d d = ci - c;
    return Eigen::Matrix3d(Ii + mi * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose()));
  };
  inertia_com = shifted(mass, com, inertia_com) + shifted(other_mass, other_com, other_inertia_com);
  mass = m;
  com = c;
}

int RobotDescription::find_link(const std::string& name) const {
  for (size_t i = 0; i < links.size(); ++i) {
    if (links[i].link == name) return static_cast<int>(i);
  }
  return -1;
}

Eigen::Isometry3d RobotDescription::link_pose(const std::string& link, const Eigen::VectorXd& q) const {
  require(q.size() == static_cast<Eigen::Index>(bodies.size()),
          "robot " + name + ": expected " + std::to_string(bodies.size()) + " joint positions, got " +
              std::to_string(q.size()));
  const int li = find_link(link);
  require(li >= 0, "robot " + name + ": no link named \"" + link + "\"");
  Eigen::Isometry3d X = links[li].X_body_link;
  for (int b = links[li].body; b >= 0; b = bodies[b].parent) {
    X = bodies[b].X_parent_joint * joint_motion(bodies[b], q[b]) * X;
  }
  return X;
}

RobotDescription parse_urdf(const std::string& xml, const std::string& where) {
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(xml);
  if (!model) throw InputError(where + ": not a valid URDF (liburdfdom rejected it; see its message above)");
  const urdf::LinkConstSharedPtr root = model->getRoot();
  if (!root) throw InputError(where + ": URDF has no root link");

  RobotDescription robot;
  robot.name = model->getName();
  robot.root_link = root->name;

  // Depth-first walk; `body` is the body the current link is fixed to, X_body_link its frame on that body.
  std::function<void(const urdf::Link&, int, const Eigen::Isometry3d&)> visit =
      [&](const urdf::Link& link, int body, const Eigen::Isometry3d& X_body_link) {
        robot.links.push_back(LinkFrame{link.name, body, X_body_link});
        for (const urdf::JointSharedPtr& joint : link.child_joints) {
          const std::string jwhere = where + ": joint \"" + joint->name + "\"";
          if (joint->mimic) throw InputError(jwhere + ": mimic joints are not supported");
          const urdf::LinkConstSharedPtr child = model->getLink(joint->child_link_name);
          if (!child) throw InputError(jwhere + ": unknown child link \"" + joint->child_link_name + "\"");
          const Eigen::Isometry3d X_body_joint = X_body_link * to_isometry(joint->parent_to_joint_origin_transform);
          double m;
          Eigen::Vector3d c;
          Eigen::Matrix3d I;
          link_mass_properties(*child, m, c, I);

          if (joint->type == urdf::Joint::FIXED) {
            if (body >= 0) {
              TreeBody& b = robot.bodies[body];
              merge_mass_properties(b.mass, b.com, b.inertia_com, m, X_body_joint * c,
                                    X_body_joint.linear() * I * X_body_joint.linear().transpose());
            }
            visit(*child, body, X_body_joint);
            continue;
          }

          TreeBody b;
          b.link = child->name;
          b.joint = joint->name;
          b.parent = body;
          b.X_parent_joint = X_body_joint;
          switch (joint->type) {
            case urdf::Joint::REVOLUTE: b.type = JointType::kRevolute; break;
            case urdf::Joint::CONTINUOUS: b.type = JointType::kContinuous; break;
            case urdf::Joint::PRISMATIC: b.type = JointType::kPrismatic; break;
            default:
              throw InputError(jwhere + ": unsupported joint type (expected revolute, continuous, prismatic or fixed)");
          }
          const Eigen::Vector3d axis(joint->axis.x, joint->axis.y, joint->axis.z);
          if (!(axis.norm() > 1e-9)) throw InputError(jwhere + ": joint axis must be nonzero");
          b.axis = axis.normalized();
          if (joint->limits) {
            b.velocity_limit = joint->limits->velocity > 0.0 ? joint->limits->velocity : INFINITY;
            b.effort_limit = joint->limits->effort > 0.0 ? joint->limits->effort : INFINITY;
            if (b.type != JointType::kContinuous) {
              b.lower = joint->limits->lower;
              b.upper = joint->limits->upper;
              if (!(b.lower < b.upper)) {
                throw InputError(jwhere + ": limit lower (" + std::to_string(b.lower) + ") must be below upper (" +
                                 std::to_string(b.upper) + ")");
              }
            }
          }
          if (joint->dynamics) {
            if (joint->dynamics->damping < 0.0) throw InputError(jwhere + ": damping must be >= 0");
            b.damping = joint->dynamics->damping;
          }
          b.mass = m;
          b.com = c;
          b.inertia_com = I;
          const int index = static_cast<int>(robot.bodies.size());
          robot.bodies.push_back(b);
          visit(*child, index, Eigen::Isometry3d::Identity());
        }
      };
  visit(*root, -1, Eigen::Isometry3d::Identity());
  // Checked after merging: a movable link may carry its mass on fixed children.
  for (const TreeBody& b : robot.bodies) {
    if (!(b.mass > 0.0)) {
      throw InputError(where + ": link \"" + b.link + "\" moves on joint \"" + b.joint +
                       "\" and needs a positive mass (its own or on links fixed to it)");
    }
  }
  return robot;
}

RobotDescription load_urdf(const std::string& path) { return parse_urdf(read_text_file(path), path); }

}  // namespace mcv::models
