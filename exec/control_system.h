#pragma once
// A ControlSystem composes a design into the function the robot's control loop calls on every tick:
//   task inputs     = task_converter(y)
//   task outputs    = task_controller(y, task inputs, task state)
//   tracking inputs = tracking_converter(y, {"task_<port>": task outputs})
//   tau             = tracking_controller(y, tracking inputs, tracking state)["tau"]
// (ARCHITECTURE.md "The method in one page"). The object is immutable; step() is a pure function of the
// measurements and the explicit controller states, so the verifier can evaluate the very object that executes as
// a closed loop anywhere in the state space. Per-worker scratch (the controllers' model plants) lives in a
// Workspace, apart from the design.

#include <Eigen/Dense>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <optional>

#include "controllers/controller.h"
#include "models/plant.h"
#include "models/scene.h"

namespace mcv::exec {

using controllers::PortValues;

// Converters are pure functions (C++ callables until the design language compiles them).
using TaskConverter = std::function<PortValues(const models::Measurements& y)>;
// task_outputs carries the task controller's outputs as "task_<port>" (e.g. "task_u").
using TrackingConverter =
    std::function<PortValues(const models::Measurements& y, const PortValues& task_outputs)>;

struct ControlSystemState {
  Eigen::VectorXd task;      // task controller's internal state
  Eigen::VectorXd tracking;  // tracking controller's internal state
  int grasp = 0;             // the carried object's phase: 0 resting, 1 held, 2 placed (the grasp sensor)
};

// The carried object's phase after a tick with measurements y, coming from `phase` (0 resting, 1 held, 2 placed):
// attached at its grasp pose and detached at its place pose by CarriedObject::at on the gripper frame (`tool` on
// the measured end-effector pose) and its twist.
int next_grasp_phase(const models::CarriedObject& object, const models::Measurements& y, int phase);

// What one tick computes.
struct ControlStep {
  Eigen::VectorXd tau;                // n_arm joint torques to hold over the next period
  std::vector<bool> saturated;        // n_arm: the tracking controller clipped joint i
  bool task_saturated = false;        // the task controller clipped its output (e.g. PID limits)
  Eigen::VectorXd task_state;         // the task controller's inputs, concatenated in port order
  Eigen::VectorXd task_control;       // the task controller's outputs, concatenated in port order
  ControlSystemState next;            // controller states after this tick
};

class ControlSystem {
 public:
  // Per-worker scratch space; make one per thread with make_workspace().
  struct Workspace {
    std::unique_ptr<controllers::ControllerWorkspace> task, tracking;
  };

  // task_controller may be null (then task_converter must be empty too, and the tracking converter receives no
  // task outputs). tracking_controller must be non-null and have an output port "tau". Throws mcv::InputError
  // otherwise, naming what is missing.
  ControlSystem(std::unique_ptr<const controllers::Controller> task_controller, TaskConverter task_converter,
                std::unique_ptr<const controllers::Controller> tracking_controller,
                TrackingConverter tracking_converter,
                std::optional<models::CarriedObject> carried_object = std::nullopt);

  const controllers::Controller* task_controller() const { return task_.get(); }
  const controllers::Controller& tracking_controller() const { return *tracking_; }
  int n_arm() const { return n_arm_; }
  const std::optional<models::CarriedObject>& carried_object() const { return carried_; }

  Workspace make_workspace() const;
  ControlSystemState initial_state() const;

  // One tick. Throws mcv::InputError when a converter returns a port the controller does not have, a wrong size,
  // or a non-finite value (the message names the converter or controller and the port), or when a converter
  // throws (its message is prefixed with "task converter: " / "tracking converter: ").
  ControlStep step(const models::Measurements& y, const ControlSystemState& state, Workspace& ws) const;

  // What the converters return at y, before any controller checks their ports (the interface obligation
  // compares these shapes with the controllers' ports): the task converter's outputs and the tracking
  // converter's outputs (fed with the task controller's outputs at y). Throws what step() throws for a failing
  // converter or controller.
  struct ConverterOutputs {
    PortValues task_inputs, tracking_inputs;
  };
  ConverterOutputs converter_outputs(const models::Measurements& y, const ControlSystemState& state,
                                     Workspace& ws) const;

 private:
  std::unique_ptr<const controllers::Controller> task_;
  TaskConverter task_converter_;
  std::unique_ptr<const controllers::Controller> tracking_;
  TrackingConverter tracking_converter_;
  std::optional<models::CarriedObject> carried_;
  int n_arm_ = 0;
  // y with measured_grasp from the phase after this tick (in `sensed` when there is a carried object).
  const models::Measurements& sense(const models::Measurements& y, const ControlSystemState& state, int& phase,
                                    models::Measurements& sensed) const;
};

}  // namespace mcv::exec
