// interface: every input port of the design's controllers is wired, and the converters' outputs have the ports'
// shapes and finite values at sample plant states, as does the control system's torque output.
//
// Shapes are measured, not declared: ControlSystem::converter_outputs evaluates the compiled converters at the
// equilibrium, at the task's initial state and at samples of the task's initial-state set, and each port's
// returned size is compared with the size its controller declares; a port a converter does not return counts as
// unwired (an optional port may be left out). ControlSystem::step at the same states must give n_arm finite
// torques.

#include "core/error.h"
#include "exec/obligation.h"
#include "exec/obligations/registry.h"

namespace mcv::exec {
namespace {

// The sizes the converters return at plant state x for every input port of the task (or tracking) controller
// (-1: not returned), before any controller checks them.
std::vector<std::pair<controllers::ResolvedPort, Eigen::Index>> returned_shapes(StateProbe& probe,
                                                                                const ControlSystem& system,
                                                                                const double* x, bool task) {
  std::vector<std::pair<controllers::ResolvedPort, Eigen::Index>> out;
  const controllers::Controller* c = task ? system.task_controller() : &system.tracking_controller();
  if (!c) return out;
  const ControlSystem::ConverterOutputs o = probe.converter_outputs_at(x);
  const PortValues& v = task ? o.task_inputs : o.tracking_inputs;
  for (const controllers::ResolvedPort& p : c->input_ports()) {
    const auto it = v.find(p.name);
    out.push_back({p, it == v.end() ? -1 : it->second.size()});
  }
  return out;
}

class InterfaceObligation final : public ObligationProcedure {
 public:
  const char* name() const override { return "interface"; }
  const char* summary() const override {
    return "every controller input port is wired; the compiled converters return the ports' shapes and finite "
           "values, and the control system finite torques, at the equilibrium, the initial state and samples of "
           "the initial-state set (a finite check at those states, not a proof for every state)";
  }
  ObligationSettings defaults(const TaskSpec& task) const override {
    ObligationSettings s = ObligationProcedure::defaults(task);
    s.samples = 50;
    return s;
  }

  verify::Obligation discharge(CertificationContext& c) const override {
    const verify::SamplingSettings s = c.sampling_of(*this);
    const Eigen::MatrixXd X = verify::sample_set(*c.initial_set, s.samples, s.seed);
    std::vector<Eigen::VectorXd> inputs = {c.x_eq, c.x_init};
    for (Eigen::Index i = 0; i < X.cols(); ++i) inputs.push_back(X.col(i));
    StateProbe probe(c.design.system, c.spec);
    const std::vector<verify::PortWiring> ports = measured_ports(probe, c, inputs.front());
    verify::ConverterCheck converters;
    converters.name = "task and tracking converters, ControlSystem::step";
    converters.rows = c.n_arm;
    converters.inputs = inputs;
    converters.evaluate = [&probe, &c](const Eigen::VectorXd& x) -> Eigen::MatrixXd {
      require_same_shapes(probe, c, x);
      return probe.step_at(x.data()).tau;
    };
    verify::Obligation ob = verify::check_interface(ports, {converters});
    ob.settings = s.to_json();
    ob.settings["states"] = "the equilibrium, the task's initial state, and the samples";
    ob.settings["initial_set"] = c.initial_set_json();
    return ob;
  }

 private:
  static const controllers::Controller* controller(const CertificationContext& c, bool task) {
    return task ? c.design.system->task_controller() : &c.design.system->tracking_controller();
  }
  // Ports with the shapes the converters return at x (size 1 x 1 ports are vectors of size 1).
  static std::vector<verify::PortWiring> measured_ports(StateProbe& probe, const CertificationContext& c,
                                                        const Eigen::VectorXd& x) {
    std::vector<verify::PortWiring> ports;
    for (bool task : {true, false}) {
      const controllers::Controller* ctl = controller(c, task);
      if (!ctl) continue;
      std::vector<std::pair<controllers::ResolvedPort, Eigen::Index>> shapes;
      try {
        shapes = returned_shapes(probe, *c.design.system, x.data(), task);
      } catch (const Error&) {
        continue;  // the converter check below reports the failure with its state
      }
      for (const auto& [port, size] : shapes) {
        if (size < 0 && port.optional) continue;
        const Eigen::Index expected = declared_size(*ctl, port.name);
        ports.push_back({ctl->info().name + "." + port.name, size >= 0, expected, 1, std::max<Eigen::Index>(size, 0),
                         size >= 0 ? 1 : 0});
      }
    }
    return ports;
  }
  static Eigen::Index declared_size(const controllers::Controller& c, const std::string& port) {
    for (const auto& p : c.input_ports())
      if (p.name == port) return p.size;
    return 0;
  }
  // Throws InputError naming the port when a converter's output at x does not have the declared size.
  static void require_same_shapes(StateProbe& probe, const CertificationContext& c, const Eigen::VectorXd& x) {
    for (bool task : {true, false}) {
      const controllers::Controller* ctl = controller(c, task);
      if (!ctl) continue;
      for (const auto& [port, size] : returned_shapes(probe, *c.design.system, x.data(), task)) {
        const Eigen::Index expected = declared_size(*ctl, port.name);
        if (size >= 0 && size != expected)
          throw InputError("port " + ctl->info().name + "." + port.name + " receives " + std::to_string(size) +
                           " values, expected " + std::to_string(expected));
        if (size < 0 && !port.optional)
          throw InputError("port " + ctl->info().name + "." + port.name + " is not wired");
      }
    }
  }
};

}  // namespace

const ObligationProcedure& interface_obligation() {
  static const InterfaceObligation o;
  return o;
}

}  // namespace mcv::exec
