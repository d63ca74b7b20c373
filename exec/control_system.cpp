#include "exec/control_system.h"

#include <algorithm>

#include "core/error.h"
#include "core/interrupt.h"
#include "models/spatial.h"

namespace mcv::exec {
namespace {

Eigen::VectorXd concatenate(const PortValues& values, const std::vector<controllers::ResolvedPort>& order) {
  Eigen::Index n = 0;
  for (const auto& p : order) {
    if (const auto it = values.find(p.name); it != values.end()) n += it->second.size();
  }
  Eigen::VectorXd out(n);
  Eigen::Index at = 0;
  for (const auto& p : order) {
    if (const auto it = values.find(p.name); it != values.end()) {
      out.segment(at, it->second.size()) = it->second;
      at += it->second.size();
    }
  }
  return out;
}

// A design's converters decide what one control step costs (up to the language's step limit per call), so every
// call is a point where a time budget or a signal stops whatever is evaluating the design: a run, an obligation's
// own loop over the duration, a linearization.
template <typename F>
PortValues call_converter(const char* which, F&& f) {
  check_interrupted(std::string("a call of the design's ") + which);
  try {
    return f();
  } catch (const Error& e) {
    throw InputError(std::string(which) + ": " + e.what());
  }
}

}  // namespace

int next_grasp_phase(const models::CarriedObject& object, const models::Measurements& y, int phase) {
  if (phase >= 2) return phase;
  const Eigen::Isometry3d X_ee = models::transform_from_pose(y.ee_pose);
  const Eigen::Isometry3d X = X_ee * object.tool;
  const Eigen::Vector3d w = y.ee_twist.head<3>();
  const Eigen::Vector3d v = y.ee_twist.tail<3>() + w.cross(X.translation() - X_ee.translation());
  return object.at(X, w, v, phase == 0 ? object.grasp : object.place) ? phase + 1 : phase;
}

ControlSystem::ControlSystem(std::unique_ptr<const controllers::Controller> task_controller,
                             TaskConverter task_converter,
                             std::unique_ptr<const controllers::Controller> tracking_controller,
                             TrackingConverter tracking_converter,
                             std::optional<models::CarriedObject> carried_object)
    : task_(std::move(task_controller)),
      task_converter_(std::move(task_converter)),
      tracking_(std::move(tracking_controller)),
      tracking_converter_(std::move(tracking_converter)),
      carried_(std::move(carried_object)) {
  require(tracking_ != nullptr, "ControlSystem: a tracking controller is required");
  require(static_cast<bool>(tracking_converter_), "ControlSystem: a tracking converter is required");
  require((task_ != nullptr) == static_cast<bool>(task_converter_),
          "ControlSystem: a task controller and its task converter go together (one is missing)");
  const auto outs = tracking_->output_ports();
  const auto tau = std::find_if(outs.begin(), outs.end(), [](const auto& p) { return p.name == "tau"; });
  require(tau != outs.end(), "ControlSystem: tracking controller " + tracking_->info().name +
                                 " has no output port \"tau\" (joint torques)");
  n_arm_ = tau->size;
}

ControlSystem::Workspace ControlSystem::make_workspace() const {
  Workspace ws;
  if (task_) ws.task = task_->make_workspace();
  ws.tracking = tracking_->make_workspace();
  return ws;
}

ControlSystemState ControlSystem::initial_state() const {
  ControlSystemState s;
  if (task_) s.task = task_->initial_state();
  s.tracking = tracking_->initial_state();
  return s;
}

const models::Measurements& ControlSystem::sense(const models::Measurements& y, const ControlSystemState& state,
                                                int& phase, models::Measurements& sensed) const {
  phase = state.grasp;
  if (!carried_) return y;
  phase = next_grasp_phase(*carried_, y, state.grasp);
  sensed = y;
  sensed.grasp_held = phase == 1 ? 1.0 : 0.0;
  sensed.grasp_placed = phase == 2 ? 1.0 : 0.0;
  return sensed;
}

ControlStep ControlSystem::step(const models::Measurements& measured, const ControlSystemState& state,
                                Workspace& ws) const {
  ControlStep out;
  models::Measurements sensed;
  const models::Measurements& y = sense(measured, state, out.next.grasp, sensed);
  PortValues task_outputs;
  if (task_) {
    const PortValues task_inputs = call_converter("task converter", [&] { return task_converter_(y); });
    controllers::ControllerOutput task = task_->compute(y, task_inputs, state.task, ws.task.get());
    out.task_state = concatenate(task_inputs, task_->input_ports());
    out.task_control = concatenate(task.outputs, task_->output_ports());
    out.task_saturated = task.any_saturated();
    out.next.task = std::move(task.next_state);
    for (auto& [name, value] : task.outputs) task_outputs["task_" + name] = std::move(value);
  }
  const PortValues tracking_inputs =
      call_converter("tracking converter", [&] { return tracking_converter_(y, task_outputs); });
  controllers::ControllerOutput tracking = tracking_->compute(y, tracking_inputs, state.tracking, ws.tracking.get());
  out.tau = std::move(tracking.outputs.at("tau"));
  out.saturated = std::move(tracking.saturated);
  if (out.saturated.empty()) out.saturated.assign(n_arm_, false);
  out.next.tracking = std::move(tracking.next_state);
  return out;
}

ControlSystem::ConverterOutputs ControlSystem::converter_outputs(const models::Measurements& measured,
                                                                 const ControlSystemState& state,
                                                                 Workspace& ws) const {
  ConverterOutputs out;
  models::Measurements sensed;
  int phase = 0;
  const models::Measurements& y = sense(measured, state, phase, sensed);
  PortValues task_outputs;
  if (task_) {
    out.task_inputs = call_converter("task converter", [&] { return task_converter_(y); });
    controllers::ControllerOutput task = task_->compute(y, out.task_inputs, state.task, ws.task.get());
    for (auto& [name, value] : task.outputs) task_outputs["task_" + name] = std::move(value);
  }
  out.tracking_inputs = call_converter("tracking converter", [&] { return tracking_converter_(y, task_outputs); });
  return out;
}

}  // namespace mcv::exec
