// The balance cart-pole's Simbody build (scene.h). -UNDEBUG, C++17 (PITFALLS.md).

#include "models/scene_builder.h"

namespace mcv::models {

void CartPoleSpec::build(SceneBuilder& b) const {
  validate();
  // The cart: a point mass at the end-effector origin, welded to the end-effector frame.
  SimTK::MobilizedBody::Weld cart(b.matter().updMobilizedBody(b.ee_body()), b.ee_frame_on_body(),
                                  SimTK::Body::Rigid(SimTK::MassProperties(cart_mass, SimTK::Vec3(0),
                                                                           SimTK::Inertia(0))),
                                  SimTK::Transform());
  b.add_frame("Cart", cart.getMobilizedBodyIndex(), SimTK::Transform());
  // PolePin frame F on the cart: z along world x, y along world z at the home pose (x = world y completes
  // it). The pole lies along the Pole frame's +y axis, so PolePin = 0 is upright and a positive angle (right
  // handed about world +x) tilts the tip towards world -y.
  Eigen::Matrix3d R_G_F;
  R_G_F.col(0) = Eigen::Vector3d::UnitY();
  R_G_F.col(1) = Eigen::Vector3d::UnitZ();
  R_G_F.col(2) = Eigen::Vector3d::UnitX();
  const Eigen::Matrix3d R_ee_F = b.ee_home_pose().linear().transpose() * R_G_F;
  const Eigen::Vector3d com(0.0, uniform_pole ? pole_length / 2 : pole_length, 0.0);
  Eigen::Matrix3d I_com = Eigen::Matrix3d::Zero();
  if (uniform_pole) {
    const double I = pole_mass * pole_length * pole_length / 12.0;  // thin rod about its centre
    I_com.diagonal() << I, 0.0, I;
  }
  SimTK::MobilizedBody::Pin pole(cart, SimTK::Transform(to_simtk(R_ee_F)),
                                 SimTK::Body::Rigid(mass_properties(pole_mass, com, I_com)), SimTK::Transform());
  b.add_frame("Pole", pole.getMobilizedBodyIndex(), SimTK::Transform());
  JointInfo j;
  j.name = "PolePin";
  j.type = "continuous";
  j.effort_limit = 0.0;
  j.damping = pin_damping;
  b.add_joint(j, pole.getMobilizedBodyIndex());
}

}  // namespace mcv::models
