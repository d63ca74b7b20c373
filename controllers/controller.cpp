#include "controllers/controller.h"

#include <algorithm>
#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

#include "core/error.h"
#include "core/suggest.h"

namespace mcv::controllers {

std::optional<double> second_order_settling_time(double kp, double kd, double fraction) {
  if (!(kp > 0.0) || !(kd > 0.0) || !std::isfinite(kp) || !std::isfinite(kd) || !(fraction > 0.0 && fraction < 1.0))
    return std::nullopt;
  const double w = std::sqrt(kp);
  Eigen::Matrix2d A;  // d/dt [e, e'/w] = [[0, w], [-w, -kd]] [e, e'/w]
  A << 0.0, w, -w, -kd;
  // Slowest decay rate |Re lambda| and fastest |lambda| of s^2 + kd s + kp.
  const double disc = kd * kd - 4.0 * kp;
  const double slow = disc > 0.0 ? 0.5 * (kd - std::sqrt(disc)) : 0.5 * kd;
  // Past t_end the norm is below fraction: the envelope (1 + |lambda| t) e^{-slow t} with slow t = 13 + ln(1/f)
  // bounds it by 3e-5 f times the condition of the modes, far below the band.
  const double t_end = (13.0 + std::log(1.0 / fraction)) / slow;
  constexpr int kSteps = 200000;  // grid resolution t_end / kSteps; the answer is rounded up to the grid
  const double dt = t_end / kSteps;
  const Eigen::Matrix2d step = (A * dt).exp();
  Eigen::Matrix2d phi = Eigen::Matrix2d::Identity();
  int last_outside = 0;
  for (int k = 1; k <= kSteps; ++k) {
    phi = step * phi;
    if (phi.operatorNorm() > fraction) last_outside = k;
  }
  return (last_outside + 1) * dt;
}

bool ControllerOutput::any_saturated() const {
  return std::any_of(saturated.begin(), saturated.end(), [](bool s) { return s; });
}

void Controller::check_inputs(const PortValues& inputs) const {
  const std::vector<ResolvedPort> ports = input_ports();
  for (const auto& entry : inputs) {
    // Not a structured binding: C++17 does not let a lambda capture one (clang rejects it, g++ allows it).
    const std::string& name = entry.first;
    const auto& value = entry.second;
    const auto it = std::find_if(ports.begin(), ports.end(), [&](const ResolvedPort& p) { return p.name == name; });
    if (it == ports.end()) {
      std::vector<std::string> names;
      for (const auto& p : ports) names.push_back(p.name);
      const std::string hint = did_you_mean(name, names);
      throw InputError(info().name + ": unknown input port \"" + name + "\"" + (hint.empty() ? "" : "; " + hint) +
                       " (ports: " + join_names(names) + ")");
    }
    // Messages are built only on failure: this runs on every control tick.
    if (value.size() != it->size) {
      throw InputError(info().name + ": input port \"" + name + "\" has " + std::to_string(value.size()) +
                       " entries, expected " + std::to_string(it->size));
    }
    if (!value.allFinite()) throw InputError(info().name + ": input port \"" + name + "\" has a non-finite entry");
  }
  for (const auto& p : ports) {
    if (!p.optional && inputs.count(p.name) == 0) {
      throw InputError(info().name + ": required input port \"" + p.name + "\" (" + std::to_string(p.size) +
                       " entries) is not wired");
    }
  }
}

}  // namespace mcv::controllers
