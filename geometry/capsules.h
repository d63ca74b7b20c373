#pragma once
// The arms' link capsules (../shared/data/collision-geometry.md): a segment p1 -> p2 in the link's own URDF frame
// and a radius, covering the link conservatively. Kinova Gen3: minimum-volume capsules enclosing the
// manufacturer's collision meshes, as published. Franka Panda: the manufacturer's self-collision capsules with
// its safety distance of 0.03 m added to every radius (without it mesh vertices lie up to 15 mm outside); the
// hand's capsules, given in the hand frame, are attached to the URDF body panda_hand (panda_link8 rotated by
// Rz(-pi/4), the same frame).

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "models/plant.h"

namespace mcv::geometry {

struct Capsule {
  std::string link;       // URDF body the capsule moves with (models::Plant::body_pose)
  std::string label;      // unique name ("forearm_link", "panda_link5 (b)", "held object")
  Eigen::Vector3d p1, p2; // segment end points in the link frame, m
  double radius = 0.0;    // m
};

// The conservative capsule set of `arm`; `gen3_vision_module` picks the Gen3 bracelet capsule.
std::vector<Capsule> arm_capsules(models::ArmType arm, bool gen3_vision_module = false);

// The safety distance the Panda's radii include (the manufacturer's).
inline constexpr double kPandaSafetyDistance = 0.03;

}  // namespace mcv::geometry
