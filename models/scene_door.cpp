// The door's Simbody build (scene.h): a Pin mobilizer on Ground about the world z axis at the hinge, the hinge
// force model as a Force::Custom, and the grasp as a Force::LinearBushing between the gripper and the handle.
// -UNDEBUG, C++17 (PITFALLS.md).

#include "models/scene_builder.h"

namespace mcv::models {
namespace {

// HingeModel::torque on the door's one mobility.
class HingeForce : public SimTK::Force::Custom::Implementation {
 public:
  HingeForce(const SimTK::MobilizedBody& door, HingeModel model) : door_(door), model_(model) {}

  void calcForce(const SimTK::State& s, SimTK::Vector_<SimTK::SpatialVec>&, SimTK::Vector_<SimTK::Vec3>&,
                 SimTK::Vector& mobility_forces) const override {
    const double tau = model_.torque(door_.getOneQ(s, 0), door_.getOneU(s, 0));
    door_.applyOneMobilityForce(s, 0, tau, mobility_forces);
  }
  // Potential energy: the spring's and the stop's. Friction dissipates; the catch (a position-dependent torque)
  // is left out, so energy checks need catch_torque = 0.
  SimTK::Real calcPotentialEnergy(const SimTK::State& s) const override {
    const double q = door_.getOneQ(s, 0);
    const double d = q - model_.spring_rest_angle;
    return 0.5 * model_.spring_stiffness * d * d + (q < 0.0 ? 0.5 * model_.stop_stiffness * q * q : 0.0);
  }

 private:
  const SimTK::MobilizedBody& door_;
  HingeModel model_;
};

}  // namespace

void DoorSpec::build(SceneBuilder& b) const {
  validate();
  // Door body frame = hinge frame at DoorHinge = 0: origin on the hinge axis at handle height, z up, the slab
  // along +y towards the handle (thickness along x, centred on the hinge line), from slab_bottom up.
  const Eigen::Vector3d hinge_at = hinge_position();
  const SimTK::Transform X_G_hinge(to_simtk(hinge_at));
  const double width = radius + handle_margin;
  const Eigen::Vector3d com(0.0, width / 2, slab_bottom + height / 2 - handle_height);
  Eigen::Matrix3d I = Eigen::Matrix3d::Zero();  // a uniform box about its centre
  I.diagonal() << mass / 12 * (width * width + height * height), mass / 12 * (thickness * thickness + height * height),
      mass / 12 * (thickness * thickness + width * width);
  SimTK::MobilizedBody::Pin door(b.matter().updGround(), X_G_hinge,
                                 SimTK::Body::Rigid(mass_properties(mass, com, I)), SimTK::Transform());
  const SimTK::MobilizedBodyIndex door_index = door.getMobilizedBodyIndex();
  // Only the handle carries a named frame: a frame on the hinge line would show designers (measured_body_poses)
  // the radius they are told only as a range.
  Eigen::Isometry3d X_hinge_handle = handle_pose(0.0);
  X_hinge_handle.translation() -= hinge_at;
  const SimTK::Transform X_door_handle = to_simtk(X_hinge_handle);
  b.add_frame("Handle", door_index, X_door_handle);
  JointInfo j;
  j.name = "DoorHinge";
  j.type = "revolute";
  j.lower = 0.0;  // the frame (HingeModel's stop); no upper stop modelled
  j.effort_limit = 0.0;
  b.add_joint(j, door_index);
  b.add_scene_force(SimTK::Force::Custom(b.forces(), new HingeForce(b.matter().getMobilizedBody(door_index), hinge)));
  if (!grasped) return;

  // The grasp: F on the gripper (grasp_offset along the end effector's z), M = the handle frame on the door.
  Eigen::Isometry3d X_ee_tool = Eigen::Isometry3d::Identity();
  X_ee_tool.translation() = Eigen::Vector3d(0.0, 0.0, grasp_offset);
  const SimTK::Transform X_B1F = b.ee_frame_on_body() * to_simtk(X_ee_tool);
  const double kr = grasp_rotational_stiffness, kt = grasp_translational_stiffness;
  const double cr = grasp_rotational_damping, ct = grasp_translational_damping;
  SimTK::Force::LinearBushing bushing(b.forces(), b.matter().updMobilizedBody(b.ee_body()), X_B1F,
                                      b.matter().updMobilizedBody(door_index), X_door_handle,
                                      SimTK::Vec6(kr, kr, kr, kt, kt, kt), SimTK::Vec6(cr, cr, cr, ct, ct, ct));
  b.add_scene_force(bushing);
  // What the handle applies to the gripper: Simbody's force on body 1 at F (world frame), shifted to the
  // end-effector origin.
  const SimTK::SimbodyMatterSubsystem* matter = &b.matter();
  const SimTK::MobilizedBodyIndex ee = b.ee_body();
  const SimTK::Vec3 p_ee_on_body = b.ee_frame_on_body().p();
  b.add_wrench_sensor("Grasp", true, [bushing, matter, ee, p_ee_on_body](const SimTK::State& s) {
    const SimTK::SpatialVec& F = bushing.getF_GF(s);
    const SimTK::Vec3 p_F = bushing.getX_GF(s).p();
    const SimTK::Vec3 p_ee = matter->getMobilizedBody(ee).findStationLocationInGround(s, p_ee_on_body);
    const SimTK::Vec3 torque = F[0] + SimTK::cross(p_F - p_ee, F[1]);
    Vector6d w;
    w << torque[0], torque[1], torque[2], F[1][0], F[1][1], F[1][2];
    return w;
  });
  b.set_arm_target(handle_pose(0.0), X_ee_tool);
}

}  // namespace mcv::models
