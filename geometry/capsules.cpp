#include "geometry/capsules.h"

namespace mcv::geometry {
namespace {

Capsule cap(const std::string& link, const std::string& label, Eigen::Vector3d p1, Eigen::Vector3d p2, double r) {
  return Capsule{link, label, p1, p2, r};
}

std::vector<Capsule> gen3(bool vision) {
  using V = Eigen::Vector3d;
  std::vector<Capsule> c = {
      cap("base_link", "base_link", V(-0.0046, 0, 0.0144), V(-0.0002, 0, 0.1454), 0.0526),
      cap("shoulder_link", "shoulder_link", V(0, 0, -0.0320), V(0, -0.0075, -0.1292), 0.0534),
      cap("half_arm_1_link", "half_arm_1_link", V(0, 0.0037, -0.0190), V(0, -0.2125, -0.0064), 0.0477),
      cap("half_arm_2_link", "half_arm_2_link", V(0, 0.0002, -0.0293), V(0, -0.0042, -0.2157), 0.0519),
      cap("forearm_link", "forearm_link", V(0, 0.0036, -0.0199), V(0, -0.1888, -0.0063), 0.0475),
      cap("spherical_wrist_1_link", "spherical_wrist_1_link", V(0, 0, -0.0298), V(0, -0.0129, -0.1059), 0.0430),
      cap("spherical_wrist_2_link", "spherical_wrist_2_link", V(0, -0.0013, -0.0199), V(0, -0.1005, -0.0002), 0.0391),
  };
  if (vision)
    c.push_back(cap("bracelet_link", "bracelet_link", V(0, 0, -0.0359), V(0, -0.0538, -0.0548), 0.0471));
  else
    c.push_back(cap("bracelet_link", "bracelet_link", V(0, 0, -0.0225), V(0, 0, -0.0546), 0.0388));
  return c;
}

std::vector<Capsule> panda() {
  using V = Eigen::Vector3d;
  const double s = kPandaSafetyDistance;
  return {
      cap("panda_link0", "panda_link0", V(-0.090, 0, 0.060), V(-0.060, 0, 0.060), 0.060 + s),
      cap("panda_link1", "panda_link1", V(0, 0, -0.333), V(0, 0, -0.050), 0.060 + s),
      cap("panda_link2", "panda_link2", V(0, 0, -0.060), V(0, 0, 0.060), 0.060 + s),
      cap("panda_link3", "panda_link3", V(0, 0, -0.220), V(0, 0, -0.070), 0.060 + s),
      cap("panda_link4", "panda_link4", V(0, 0, -0.060), V(0, 0, 0.060), 0.060 + s),
      cap("panda_link5", "panda_link5 (a)", V(0, 0, -0.310), V(0, 0, -0.210), 0.060 + s),
      cap("panda_link5", "panda_link5 (b)", V(0, 0.08, -0.200), V(0, 0.08, -0.060), 0.025 + s),
      cap("panda_link6", "panda_link6", V(0, 0, -0.070), V(0, 0, 0.010), 0.050 + s),
      cap("panda_link7", "panda_link7 (a)", V(0, 0, -0.060), V(0, 0, 0.080), 0.040 + s),
      cap("panda_link7", "panda_link7 (b)", V(0.0389, 0.0389, 0.082), V(0.0460, 0.0460, 0.082), 0.030 + s),
      cap("panda_hand", "hand (a)", V(0, -0.05, 0.04), V(0, 0.05, 0.04), 0.040 + s),
      cap("panda_hand", "hand (b)", V(0, -0.05, 0.10), V(0, 0.05, 0.10), 0.020 + s),
  };
}

}  // namespace

std::vector<Capsule> arm_capsules(models::ArmType arm, bool gen3_vision_module) {
  return arm == models::ArmType::kKinovaGen3 ? gen3(gen3_vision_module) : panda();
}

}  // namespace mcv::geometry
