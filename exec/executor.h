#pragma once
// The executor: runs a ControlSystem on a Robot (exec/robot_interface.h: the Simbody plant or a network robot)
// the way a robot's control loop does. At each tick t_k = t0 + k T it reads the measurements, computes the
// torques, and holds them constant (zero-order hold) until t_{k+1} (robot.advance). Every tick is recorded in a
// Trajectory, from the robot's measured states.

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "core/io.h"
#include "exec/control_system.h"
#include "exec/robot_interface.h"
#include "models/plant.h"

namespace mcv::exec {

// One control tick: the state at t, the torques held over [t, t + T], and what the controllers saw and said.
struct TrajectorySample {
  double time = 0.0;
  Eigen::VectorXd q, qdot;          // nq, plant coordinates (arm joints, then object joints)
  Eigen::VectorXd tau;              // n_arm
  std::vector<bool> saturated;      // n_arm
  bool task_saturated = false;
  Eigen::VectorXd task_state;       // task controller inputs
  Eigen::VectorXd task_control;     // task controller outputs
  models::Vector6d ee_pose = models::Vector6d::Zero();  // [roll, pitch, yaw, x, y, z]
};

struct Trajectory {
  std::vector<std::string> joint_names;  // nq, q order
  int n_arm = 0;
  double control_period = 0.0;
  std::vector<TrajectorySample> samples;

  // CSV with a header row: time, q_<joint>..., qdot_<joint>..., tau_<joint>..., saturated_<joint>...,
  // task_saturated, task_state_<i>..., task_control_<i>..., ee_roll, ee_pitch, ee_yaw, ee_x, ee_y, ee_z.
  std::string to_csv() const;
  // {"joint_names", "n_arm", "control_period", "time": [...], "q": [[...]...], "qdot", "tau", "saturated",
  //  "task_saturated", "task_state", "task_control", "ee_pose"} (one row per sample).
  Json to_json() const;
  // Atomic writes (core/io.h): an interrupted run leaves no half-written file. Throw mcv::InputError.
  void write_csv(const std::string& path) const;
  void write_json(const std::string& path) const;
};

struct RunOptions {
  double control_period = 1e-3;   // s (1 kHz)
  double duration = 10.0;         // s; the run has round(duration / control_period) ticks
  // A run is declared diverged (and stopped) when any |qdot_i| exceeds this (rad/s or m/s) or a value is not
  // finite: far beyond any arm's velocity limits, so only a genuinely unstable loop trips it.
  double divergence_velocity = 50.0;
};

enum class RunStatus { kCompleted, kDiverged, kIntegratorFailure, kRobotFault };
// "completed" | "diverged" | "integrator_failure" | "robot_fault"
const char* to_string(RunStatus s);

struct RunResult {
  RunStatus status = RunStatus::kCompleted;
  std::string message;       // why it stopped early (empty when completed)
  double end_time = 0.0;     // plant time when the run stopped
  Trajectory trajectory;
};

// Runs `system` on `plant` from the plant's current state and time. Throws mcv::InputError for invalid options
// (non-positive period or duration) or a system whose torque size differs from plant.n_arm(), and passes on
// design errors from ControlSystem::step; numerical outcomes (divergence, integrator failure) are reported in
// RunResult::status.
RunResult run(const ControlSystem& system, models::Plant& plant, const RunOptions& options = {});

// The same loop on any Robot, from its current state and time: run(system, plant) is this on
// SimulatedRobot(plant). A RobotFault from the robot ends the run with RunStatus::kRobotFault; robot.stop() is
// called however the run ends. Divergence is tested on the robot's state after each advance() (for a network
// robot, the latest state it reported).
RunResult run(const ControlSystem& system, Robot& robot, const RunOptions& options = {});

}  // namespace mcv::exec
