#pragma once
// A control system run on a task as the task specifies it: a fresh plant at the task's initial state, the executor
// at the task's control rate for its duration, and the task's success criterion on the trajectory. The one place
// that turns a TaskSpec into a run: synthesis (its rollouts and the gated run) and `mcverify run` use it.

#include "exec/control_system.h"
#include "exec/executor.h"
#include "exec/success.h"
#include "exec/task_spec.h"

namespace mcv::exec {

// Throws what Plant, TaskSpec::apply_initial_state and run() throw.
RunResult run_task(const ControlSystem& system, const TaskSpec& task);

// The executor's options for `task`: its control period and duration.
RunOptions run_options(const TaskSpec& task);

// A run of the task from plant state x0 = [q; qdot] (2 nq) at time 0 on `plant` (built from task.plant_spec()):
// the runs of the task_success obligation. Throws what run() throws, and InputError for a wrong-sized x0.
RunResult run_task_from(const ControlSystem& system, const TaskSpec& task, models::Plant& plant,
                        const Eigen::VectorXd& x0);

// The task's success criterion: its registered kind's evaluation (exec/success.h; e.g. evaluate_balance with
// task.balance, whose min_duration is the task's duration).
// A run that stopped early (diverged, integrator failure) fails with a first check "run_completed" saying why.
SuccessReport evaluate_task(const RunResult& run, const TaskSpec& task);

}  // namespace mcv::exec
