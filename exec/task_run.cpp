#include "exec/task_run.h"

namespace mcv::exec {

RunResult run_task(const ControlSystem& system, const TaskSpec& task) {
  models::Plant plant(task.plant_spec());
  task.apply_initial_state(plant);
  RunOptions options;
  options.control_period = task.control_period();
  options.duration = task.duration;
  return run(system, plant, options);
}

SuccessReport evaluate_task(const RunResult& run, const TaskSpec& task) {
  SuccessReport report = evaluate_balance(run.trajectory, task.balance);
  if (run.status != RunStatus::kCompleted) {
    report.status = SuccessStatus::kFailed;
    report.checks.insert(report.checks.begin(),
                         CriterionCheck{"run_completed", false, run.end_time, task.duration,
                                        std::string("the run stopped early (") + to_string(run.status) +
                                            "): " + run.message});
  }
  return report;
}

}  // namespace mcv::exec
