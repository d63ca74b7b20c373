#include "controllers/controller.h"

#include <algorithm>

#include "core/error.h"
#include "core/suggest.h"

namespace mcv::controllers {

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
