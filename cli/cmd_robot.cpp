// `mcverify robot NAME`: a robot's joints, limits and end-effector pose at a configuration.

#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "cli/command.h"
#include "core/error.h"
#include "core/io.h"
#include "models/plant.h"

namespace {

using mcv::Json;
using mcv::models::Plant;

const char* const kHelp = R"(Prints the robot's joints (name, type, position limits, velocity and effort limits, viscous damping)
and the end-effector pose [roll, pitch, yaw, x, y, z] (rad, m; R = Rz(yaw) Ry(pitch) Rx(roll)) at q.
NAME: kinova_gen3 (end effector: end_effector_link) | franka_panda (end effector: the flange, panda_link8).
--q defaults to the reference configuration (Gen3 "home", Panda "ready").
JSON (--json): "robot", "ee_frame", "q", "joints": [{"name", "type", "index", "lower", "upper",
  "velocity_limit", "effort_limit", "damping"}] (infinite limits as null), "ee_pose": [roll, pitch, yaw, x, y, z].
Every --q value must lie within its joint's position limits (the URDF's; continuous joints have none).
Exit codes: 0 success; 2 bad input (unknown robot, malformed --q, wrong number of values, or a value outside its
            joint's limits).)";

struct Options {
  std::string name;
  std::string q;
  bool json = false;
};

Eigen::VectorXd parse_q(const std::string& text, int expected) {
  std::vector<double> values;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    while (used < item.size() && std::isspace(static_cast<unsigned char>(item[used]))) ++used;
    if (item.empty() || used != item.size() || !std::isfinite(v)) {
      throw mcv::InputError("--q: value " + std::to_string(values.size() + 1) + " (\"" + item +
                            "\") is not a finite number");
    }
    values.push_back(v);
  }
  if (static_cast<int>(values.size()) != expected) {
    throw mcv::InputError("--q: expected " + std::to_string(expected) + " comma-separated joint positions (rad), got " +
                          std::to_string(values.size()));
  }
  return Eigen::Map<const Eigen::VectorXd>(values.data(), expected);
}

// Throws InputError naming the first joint whose --q value lies outside its position limits.
void require_within_limits(const Plant& plant, const Eigen::VectorXd& q) {
  for (const auto& j : plant.joints()) {
    const double v = q[j.index];
    if (v >= j.lower && v <= j.upper) continue;
    char buf[160];
    std::snprintf(buf, sizeof buf, "--q: value %d (%s = %.6g rad) is outside the joint's limits [%.6g, %.6g] rad",
                  j.index + 1, j.name.c_str(), v, j.lower, j.upper);
    throw mcv::InputError(buf);
  }
}

Json limit(double x) { return std::isfinite(x) ? Json(x) : Json(nullptr); }

std::string text_limit(double x) {
  if (!std::isfinite(x)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4f", x);
  return buf;
}

int run(const Options& opt) {
  mcv::models::PlantSpec spec;
  spec.arm = mcv::models::arm_type_from_name(opt.name);
  Plant plant(spec);
  if (!opt.q.empty()) {
    const Eigen::VectorXd q = parse_q(opt.q, plant.nq());
    require_within_limits(plant, q);
    plant.set_q(q);
  }
  const Eigen::VectorXd q = plant.q();
  const mcv::models::Vector6d pose = plant.ee_pose();

  if (opt.json) {
    Json joints = Json::array();
    for (const auto& j : plant.joints()) {
      joints.push_back({{"name", j.name},
                        {"type", j.type},
                        {"index", j.index},
                        {"lower", limit(j.lower)},
                        {"upper", limit(j.upper)},
                        {"velocity_limit", limit(j.velocity_limit)},
                        {"effort_limit", limit(j.effort_limit)},
                        {"damping", j.damping}});
    }
    Json out;
    out["robot"] = opt.name;
    out["ee_frame"] = plant.ee_frame_name();
    out["q"] = mcv::vector_to_json(q);
    out["joints"] = joints;
    out["ee_pose"] = mcv::vector_to_json(pose);
    mcv::cli::emit_json(out, "");
    return 0;
  }
  std::printf("robot %s (end effector: %s)\n", opt.name.c_str(), plant.ee_frame_name().c_str());
  std::printf("%-10s %-10s %10s %10s %10s %10s %8s %10s\n", "joint", "type", "lower", "upper", "velocity", "effort",
              "damping", "q");
  for (const auto& j : plant.joints()) {
    std::printf("%-10s %-10s %10s %10s %10s %10s %8.4f %10.5f\n", j.name.c_str(), j.type.c_str(),
                text_limit(j.lower).c_str(), text_limit(j.upper).c_str(), text_limit(j.velocity_limit).c_str(),
                text_limit(j.effort_limit).c_str(), j.damping, q[j.index]);
  }
  std::printf("ee_pose [roll, pitch, yaw, x, y, z] = [%.5f, %.5f, %.5f, %.5f, %.5f, %.5f]\n", pose[0], pose[1],
              pose[2], pose[3], pose[4], pose[5]);
  return 0;
}

mcv::cli::RunFn setup(CLI::App& sub) {
  auto opt = std::make_shared<Options>();
  sub.add_option("NAME", opt->name, "kinova_gen3 | franka_panda")->required();
  sub.add_option("--q", opt->q, "joint positions q1,q2,... in rad (default: the reference configuration)");
  sub.add_flag("--json", opt->json, "machine output (JSON on stdout)");
  sub.footer(kHelp);
  return [opt] { return run(*opt); };
}

MCV_REGISTER_COMMAND("robot", "print a robot's joints, limits and end-effector pose", setup);

}  // namespace
