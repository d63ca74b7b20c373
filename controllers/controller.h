#pragma once
// The controller interface shared by every controller template.
//
// A controller is an immutable object (its arguments and gains are fixed at construction) whose output is a pure
// function of the measurements, its input ports and an explicit internal state vector (e.g. a PID integrator):
//   (outputs, next_state) = compute(y, inputs, state, workspace).
// Nothing is remembered between calls except through `state`, so the verifier can evaluate the same controller
// anywhere in the state space and many workers can share one controller. Scratch space that needs a model of
// the robot (a Plant to evaluate M(q), J(q), bias(q, qdot)) lives in a ControllerWorkspace, one per worker.

#include <Eigen/Dense>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "controllers/template.h"
#include "models/plant.h"

namespace mcv::controllers {

// Values on named ports (each a column vector).
using PortValues = std::map<std::string, Eigen::VectorXd>;

// A port of a constructed controller, with its size resolved.
struct ResolvedPort {
  std::string name;
  int size = 0;
  bool optional = false;
};

// Per-worker scratch space of a controller (e.g. the model plant of an arm controller). Not thread safe; make one
// per worker with Controller::make_workspace().
class ControllerWorkspace {
 public:
  virtual ~ControllerWorkspace() = default;
};

struct ControllerOutput {
  PortValues outputs;
  Eigen::VectorXd next_state;       // same size as the state passed in
  // One flag per entry of the saturating output (torques, or PID outputs): true when that entry was clipped to its
  // limit on this call. Empty for controllers that never saturate.
  std::vector<bool> saturated;
  bool any_saturated() const;
};

// The fraction of an initial error at which error_settling_time() calls the error dynamics settled (5 %, the
// control engineer's usual settling band).
inline constexpr double kSettlingFraction = 0.05;

// The settling time of e'' + kd e' + kp e = 0 to kSettlingFraction: the smallest t with |exp(A s)| <= fraction for
// every s >= t, A = [[0, 1], [-kp, -kd]] in the coordinates [e, e' / sqrt(kp)] (so that a unit error and a unit
// scaled rate count alike); nullopt unless kp > 0 and kd > 0 (an undamped or position-free loop never settles).
std::optional<double> second_order_settling_time(double kp, double kd, double fraction = kSettlingFraction);

class Controller {
 public:
  virtual ~Controller() = default;

  // The template this controller instantiates (name, ports, obligations).
  virtual const TemplateInfo& info() const = 0;
  virtual std::vector<ResolvedPort> input_ports() const = 0;
  virtual std::vector<ResolvedPort> output_ports() const = 0;

  // Internal state at the start of a run (size 0 for stateless controllers).
  virtual Eigen::VectorXd initial_state() const { return Eigen::VectorXd(); }
  // Scratch space for compute(); nullptr when the controller needs none.
  virtual std::unique_ptr<ControllerWorkspace> make_workspace() const { return nullptr; }

  // How long this controller's own error dynamics take to settle to kSettlingFraction of an initial error, when the
  // controller makes them model-exact (e.g. unit-inertia spring-dampers in operational space), in seconds;
  // nullopt when they depend on the robot's inertia or never settle. A task model that assumes the tracking
  // controller realizes its command holds after this transient (exec/obligations/model_fidelity.cpp).
  virtual std::optional<double> error_settling_time() const { return std::nullopt; }

  // Evaluates the controller. Every required input port must be present with its resolved size; unknown port
  // names are rejected. Throws mcv::InputError naming the controller, the port, the expected and the found size.
  // `workspace` must come from this controller's make_workspace() (may be nullptr when that returns nullptr).
  virtual ControllerOutput compute(const models::Measurements& y, const PortValues& inputs,
                                   const Eigen::VectorXd& state, ControllerWorkspace* workspace) const = 0;

 protected:
  // Checks `inputs` against input_ports() as described for compute().
  void check_inputs(const PortValues& inputs) const;
};

}  // namespace mcv::controllers
