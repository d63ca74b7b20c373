#pragma once
// What a scene element's build() gets (models/ only: Simbody types; include only from -UNDEBUG C++17 units).
// The plant (plant.cpp) owns everything referenced here; elements add bodies, frames, joints, force elements,
// wrench sensors and at most one arm target through it.

#include <Simbody.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <functional>
#include <string>

#include "models/plant.h"
#include "models/urdf_loader.h"

namespace mcv::models {

// The wrench [torque; force] (world frame) a sensor reads at a state realized to Stage::Velocity.
using WrenchReader = std::function<Vector6d(const SimTK::State&)>;

class SceneBuilder {
 public:
  virtual ~SceneBuilder() = default;
  virtual SimTK::SimbodyMatterSubsystem& matter() = 0;
  virtual SimTK::GeneralForceSubsystem& forces() = 0;
  virtual ArmType arm() const = 0;
  virtual const RobotDescription& robot() const = 0;
  // The end effector: its mobilized body, the end-effector frame on it, and its world pose at home.
  virtual SimTK::MobilizedBodyIndex ee_body() const = 0;
  virtual const SimTK::Transform& ee_frame_on_body() const = 0;
  virtual const Eigen::Isometry3d& ee_home_pose() const = 0;

  // A named frame (measured_body_poses); throws mcv::InputError when the name is taken.
  virtual void add_frame(const std::string& name, SimTK::MobilizedBodyIndex body, const SimTK::Transform& X) = 0;
  // A 1-DoF object joint moving `body` (index and actuated are set here: the next coordinate, unactuated).
  virtual void add_joint(JointInfo joint, SimTK::MobilizedBodyIndex body) = 0;
  // A force element of the scene: forward_dynamics() adds its contribution (the integrator sees every force).
  virtual void add_scene_force(const SimTK::Force& force) = 0;
  // A wrench sensor (Plant::wrench); at_end_effector: it also adds to measurements().ee_wrench, so it must be
  // what the environment applies to the end effector, about the end-effector origin.
  virtual void add_wrench_sensor(const std::string& name, bool at_end_effector, WrenchReader read) = 0;
  // The arm must start with the frame X_ee_tool (on the end-effector frame) at X_G_target: the plant solves the
  // inverse kinematics from the home configuration (Plant::start_arm_configuration). At most one per scene.
  virtual void set_arm_target(const Eigen::Isometry3d& X_G_target, const Eigen::Isometry3d& X_ee_tool) = 0;
};

SimTK::Vec3 to_simtk(const Eigen::Vector3d& v);
SimTK::Rotation to_simtk(const Eigen::Matrix3d& R);
SimTK::Transform to_simtk(const Eigen::Isometry3d& X);
Eigen::Vector3d to_eigen(const SimTK::Vec3& v);
Eigen::Isometry3d to_eigen(const SimTK::Transform& X);
// Rigid-body mass properties about the body origin from URDF-style data (inertia about the COM).
SimTK::MassProperties mass_properties(double mass, const Eigen::Vector3d& com, const Eigen::Matrix3d& I);

}  // namespace mcv::models
