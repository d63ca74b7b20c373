#include "exec/executor.h"

#include <cmath>
#include <iomanip>
#include <sstream>

#include "core/error.h"
#include "core/format.h"
#include "core/interrupt.h"

namespace mcv::exec {
namespace {

void append(std::ostringstream& s, const Eigen::VectorXd& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) s << ',' << v[i];
}

Json bools_to_json(const std::vector<bool>& b) {
  Json j = Json::array();
  for (bool x : b) j.push_back(x);
  return j;
}

}  // namespace

const char* to_string(RunStatus s) {
  switch (s) {
    case RunStatus::kCompleted: return "completed";
    case RunStatus::kDiverged: return "diverged";
    case RunStatus::kIntegratorFailure: return "integrator_failure";
    case RunStatus::kRobotFault: return "robot_fault";
  }
  return "unknown";
}

std::string Trajectory::to_csv() const {
  std::ostringstream s;
  s << std::setprecision(17);
  s << "time";
  for (const auto& n : joint_names) s << ",q_" << n;
  for (const auto& n : joint_names) s << ",qdot_" << n;
  for (int i = 0; i < n_arm; ++i) s << ",tau_" << joint_names[i];
  for (int i = 0; i < n_arm; ++i) s << ",saturated_" << joint_names[i];
  s << ",task_saturated";
  const Eigen::Index ns = samples.empty() ? 0 : samples.front().task_state.size();
  const Eigen::Index nc = samples.empty() ? 0 : samples.front().task_control.size();
  for (Eigen::Index i = 0; i < ns; ++i) s << ",task_state_" << i;
  for (Eigen::Index i = 0; i < nc; ++i) s << ",task_control_" << i;
  s << ",ee_roll,ee_pitch,ee_yaw,ee_x,ee_y,ee_z\n";
  for (const TrajectorySample& x : samples) {
    s << x.time;
    append(s, x.q);
    append(s, x.qdot);
    append(s, x.tau);
    for (bool b : x.saturated) s << ',' << (b ? 1 : 0);
    s << ',' << (x.task_saturated ? 1 : 0);
    append(s, x.task_state);
    append(s, x.task_control);
    append(s, x.ee_pose);
    s << '\n';
  }
  return s.str();
}

Json Trajectory::to_json() const {
  Json j = {{"joint_names", joint_names}, {"n_arm", n_arm}, {"control_period", control_period}};
  Json time = Json::array(), q = Json::array(), qdot = Json::array(), tau = Json::array(), sat = Json::array(),
       task_sat = Json::array(), ts = Json::array(), tc = Json::array(), ee = Json::array();
  for (const TrajectorySample& x : samples) {
    time.push_back(x.time);
    q.push_back(vector_to_json(x.q));
    qdot.push_back(vector_to_json(x.qdot));
    tau.push_back(vector_to_json(x.tau));
    sat.push_back(bools_to_json(x.saturated));
    task_sat.push_back(x.task_saturated);
    ts.push_back(vector_to_json(x.task_state));
    tc.push_back(vector_to_json(x.task_control));
    ee.push_back(vector_to_json(x.ee_pose));
  }
  j["time"] = time;
  j["q"] = q;
  j["qdot"] = qdot;
  j["tau"] = tau;
  j["saturated"] = sat;
  j["task_saturated"] = task_sat;
  j["task_state"] = ts;
  j["task_control"] = tc;
  j["ee_pose"] = ee;
  return j;
}

void Trajectory::write_csv(const std::string& path) const { write_file_atomic(path, to_csv()); }
void Trajectory::write_json(const std::string& path) const { write_file_atomic(path, to_json().dump(1) + "\n"); }

SimulatedRobot::SimulatedRobot(models::Plant& plant) : plant_(plant) {
  for (const auto& j : plant.joints()) names_.push_back(j.name);
}

RunResult run(const ControlSystem& system, models::Plant& plant, const RunOptions& options) {
  SimulatedRobot robot(plant);
  return run(system, robot, options);
}

namespace {

// Calls Robot::stop() however the run loop ends (completed, stopped early, or an exception).
struct StopOnExit {
  Robot& robot;
  ~StopOnExit() { robot.stop(); }
};

// The divergence test of RunOptions::divergence_velocity on the robot's current state; "" when none.
std::string divergence(const Robot& robot, const RunOptions& options) {
  const Eigen::VectorXd qdot = robot.qdot();
  if (qdot.allFinite() && robot.q().allFinite() && qdot.cwiseAbs().maxCoeff() <= options.divergence_velocity)
    return "";
  std::ostringstream m;
  m << "diverged at t = " << robot.time() << " s: max |qdot| = " << qdot.cwiseAbs().maxCoeff() << " exceeds "
    << options.divergence_velocity;
  return m.str();
}

// One control step; a design's own run-time failure (a converter dividing by zero, a NaN) says where the plant
// was when it happened, so the designer gets the state with the step and line (issue 15).
ControlStep step_or_explain(const ControlSystem& system, const models::Measurements& y, const ControlSystemState& state,
                            ControlSystem::Workspace& ws, Robot& robot) {
  const auto where = [&](const char* what) {
    return std::string(what) + " (at t = " + format_number(y.time) + " s, with the plant at q = " +
           format_vector(robot.q()) + ", qdot = " + format_vector(robot.qdot()) + ")";
  };
  try {
    return system.step(y, state, ws);
  } catch (const InputError& e) {  // the same kinds of error, with the state
    throw InputError(where(e.what()));
  } catch (const NumericalError& e) {
    throw NumericalError(where(e.what()));
  }
}

}  // namespace

RunResult run(const ControlSystem& system, Robot& robot, const RunOptions& options) {
  require(std::isfinite(options.control_period) && options.control_period > 0.0,
          "run: control_period must be positive and finite, got " + std::to_string(options.control_period));
  require(std::isfinite(options.duration) && options.duration > 0.0,
          "run: duration must be positive and finite, got " + std::to_string(options.duration));
  require(system.n_arm() == robot.n_arm(), "run: the control system outputs " + std::to_string(system.n_arm()) +
                                               " torques, the plant has " + std::to_string(robot.n_arm()) +
                                               " arm joints");
  StopOnExit stop_on_exit{robot};
  RunResult result;
  Trajectory& traj = result.trajectory;
  traj.joint_names = robot.joint_names();
  traj.n_arm = robot.n_arm();
  traj.control_period = options.control_period;

  const long ticks = std::lround(options.duration / options.control_period);
  traj.samples.reserve(static_cast<std::size_t>(ticks));
  ControlSystem::Workspace ws = system.make_workspace();
  ControlSystemState state = system.initial_state();
  const double t0 = robot.time();

  // One measurement bundle for the whole run: Plant::measurements(Measurements&) refills its maps in place.
  models::Measurements y;
  for (long k = 0; k < ticks; ++k) {
    check_interrupted("a run (control tick)");
    try {
      robot.measurements(y);
    } catch (const RobotFault& e) {
      result.status = RunStatus::kRobotFault;
      result.message = e.what();
      break;
    }
    ControlStep step = step_or_explain(system, y, state, ws, robot);

    TrajectorySample sample;
    sample.time = y.time;
    sample.q = robot.q();
    sample.qdot = robot.qdot();
    sample.tau = step.tau;
    sample.saturated = step.saturated;
    sample.task_saturated = step.task_saturated;
    sample.task_state = std::move(step.task_state);
    sample.task_control = std::move(step.task_control);
    sample.ee_pose = y.ee_pose;
    traj.samples.push_back(std::move(sample));
    state = std::move(step.next);

    // Compute tick times from k so that rounding never accumulates over a long run.
    try {
      robot.advance(step.tau, t0 + static_cast<double>(k + 1) * options.control_period);
    } catch (const NumericalError& e) {
      result.status = RunStatus::kIntegratorFailure;
      result.message = e.what();
      break;
    } catch (const RobotFault& e) {
      result.status = RunStatus::kRobotFault;
      result.message = e.what();
      break;
    }
    if (std::string why = divergence(robot, options); !why.empty()) {
      result.status = RunStatus::kDiverged;
      result.message = std::move(why);
      break;
    }
  }
  result.end_time = robot.time();
  return result;
}

}  // namespace mcv::exec
