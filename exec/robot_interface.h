#pragma once
// The robot the executor drives (ARCHITECTURE.md "Execution"): the Simbody plant (SimulatedRobot, below) or a
// network robot behind the bridge protocol (bridge/network_robot.h). The executor (exec/executor.h) calls, per
// control tick k at t_k = t0 + k T:
//   measurements(y)      the state at t_k as the design sees it (for a network robot: blocks until the robot's
//                        state message for the next tick arrives);
//   q(), qdot()          the same state, in plant coordinates (recorded in the trajectory);
//   advance(tau, t_end)  tau (n_arm) held from t_k to t_end = t_{k+1} (zero-order hold). The simulated robot
//                        integrates to t_end before it returns; a network robot sends the command and returns
//                        (the next measurements() reads the robot's state at its next tick);
// and stop() once at the end of every run, completed or not (also when an exception leaves the loop), to bring
// the robot to rest and release it. So the control system the verifier certified is the very object that drives
// either robot: only this interface differs.

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "core/error.h"
#include "models/plant.h"

namespace mcv::exec {

// The robot stopped, faulted or could not be reached during a run (a network robot's watchdog or limits, a lost
// link, a missed-deadline budget). The executor ends the run with RunStatus::kRobotFault and this message.
class RobotFault : public Error {
 public:
  explicit RobotFault(const std::string& what) : Error(ExitCode::kRefuted, what) {}
};

class Robot {
 public:
  virtual ~Robot() = default;
  virtual const std::vector<std::string>& joint_names() const = 0;  // nq, q order
  virtual int n_arm() const = 0;
  virtual double time() const = 0;  // s, the time of the current state
  virtual Eigen::VectorXd q() const = 0;
  virtual Eigen::VectorXd qdot() const = 0;
  // Throws RobotFault when the robot cannot supply its state.
  virtual void measurements(models::Measurements& y) = 0;
  // Throws NumericalError (integrator failure), RobotFault, or InputError for a wrong-sized or non-finite tau.
  virtual void advance(const Eigen::VectorXd& tau, double t_end) = 0;
  // Brings the robot to rest and releases it; idempotent, never throws.
  virtual void stop() noexcept {}
};

// The Simbody plant as a Robot: measurements, q, qdot and advance are the plant's own (no copy of its state).
class SimulatedRobot : public Robot {
 public:
  explicit SimulatedRobot(models::Plant& plant);
  const std::vector<std::string>& joint_names() const override { return names_; }
  int n_arm() const override { return plant_.n_arm(); }
  double time() const override { return plant_.time(); }
  Eigen::VectorXd q() const override { return plant_.q(); }
  Eigen::VectorXd qdot() const override { return plant_.qdot(); }
  void measurements(models::Measurements& y) override { plant_.measurements(y); }
  void advance(const Eigen::VectorXd& tau, double t_end) override { plant_.advance(tau, t_end); }

 private:
  models::Plant& plant_;
  std::vector<std::string> names_;
};

}  // namespace mcv::exec
