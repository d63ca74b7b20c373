#pragma once
// The closed loop that really runs: a ControlSystem on the Simbody Plant, as a verify::ClosedLoop, so that the
// certification engine (verify/linearize.h, verify/obligations.h, verify/ensemble.h) analyses the very objects
// the executor (exec/executor.h) runs.
//
// State x = [q; qdot] (n = 2 nq): the plant's coordinates in Plant order (arm joints Actuator1..N, then the
// object joints such as PolePin), then their rates. Input u = tau (m = n_arm), the arm torques.
//
// Two time models of the same loop:
//   kSampledData  x' = f(t, x, u) = [qdot; qddot(q, qdot, u)] (Plant::forward_dynamics), and
//                 u = k(t, x) = system.step(measurements of the plant at (t, x)).tau, held over each period T
//                 (zero-order hold). Integrated by verify's CVODE engine; linearized by verify's exact ZOH formula
//                 Phi = e^{A_c T} + int_0^T e^{A_c s} ds B_c K_x.
//   kDiscrete     x_{j+1} = Phi(t_j, x_j): the one-period map exactly as the executor computes it: measurements,
//                 system.step, then Plant::advance(tau, t_j + T) with tau held (Simbody's error-controlled
//                 integrator at the spec's integrator_accuracy). Like the executor, step() continues the
//                 integrator (with its step-size history) when called at exactly the state where the previous
//                 step() ended and at its end time (to 1e-9 T): iterating the map then reproduces an executor run
//                 up to the rounding of the tick times (t + T here, t0 + (k + 1) T there). Any other call restarts
//                 the integrator at (t, x) (Plant::set_q/set_qdot), so Phi(t, x) as a function differs from the
//                 continued one only at the integrator's accuracy (options.integrator_accuracy).
//
// Controller states: the executor threads ControlSystemState through the ticks. This loop supports stateless
// control systems only (ControlSystem::initial_state() of size 0 for both controllers, as for the balance
// design: LQRController + PoseForceController, or a JointStiffnessController); a stateful one (e.g. a
// PIDController, whose state holds the previous call's time and error) is rejected with an InputError at
// construction, because its state is not part of x and would make the map depend on the history.
//
// Threads: each instance owns a Plant and a ControlSystem::Workspace (not thread safe, one per worker);
// clone() builds a new Plant from the same PlantSpec and a new workspace, and shares the immutable
// ControlSystem.

#include <Eigen/Dense>
#include <memory>
#include <string>

#include "exec/control_system.h"
#include "models/plant.h"
#include "verify/closed_loop.h"
#include "verify/linearize.h"
#include "verify/obligations.h"

namespace mcv::exec {

struct PlantLoopOptions {
  verify::TimeModel time_model = verify::TimeModel::kSampledData;  // kSampledData or kDiscrete
  double control_period = 1e-3;  // T > 0, s (the executor's RunOptions::control_period)
  std::string name;              // for reports; empty: "<arm> plant loop (sampled_data|discrete, T = ...)"
};

// The closed loop of `system` on a Plant built from `spec` (see above). Throws mcv::InputError when system is
// null, time_model is kContinuous, control_period is not positive and finite, the system's torque count differs
// from the plant's n_arm, or the system is stateful (the message names the controller).
std::unique_ptr<verify::ClosedLoop> make_plant_closed_loop(std::shared_ptr<const ControlSystem> system,
                                                           const models::PlantSpec& spec,
                                                           const PlantLoopOptions& options = {});

// x = [q; qdot] of a plant's current state (2 nq).
Eigen::VectorXd plant_loop_state(const models::Plant& plant);
// x = [q; 0] (2 nq). Throws mcv::InputError when q is empty.
Eigen::VectorXd plant_loop_state(const Eigen::VectorXd& q);

}  // namespace mcv::exec
