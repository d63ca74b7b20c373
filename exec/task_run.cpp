#include "exec/task_run.h"

#include "core/error.h"

namespace mcv::exec {

RunResult run_task(const ControlSystem& system, const TaskSpec& task) {
  models::Plant plant(task.plant_spec());
  task.apply_initial_state(plant);
  return run(system, plant, run_options(task));
}

RunOptions run_options(const TaskSpec& task) {
  RunOptions options;
  options.control_period = task.control_period();
  options.duration = task.duration;
  return options;
}

RunResult run_task_from(const ControlSystem& system, const TaskSpec& task, models::Plant& plant,
                        const Eigen::VectorXd& x0) {
  const int nq = plant.nq();
  require(x0.size() == 2 * nq, "run_task_from: expected a state of " + std::to_string(2 * nq) + " entries");
  plant.set_time(0.0);
  plant.set_state(x0.head(nq), x0.tail(nq));
  return run(system, plant, run_options(task));
}

SuccessReport evaluate_task(const RunResult& run, const TaskSpec& task) {
  const SuccessKind* kind = find_success_kind(task.success_kind);
  require(kind != nullptr, task.source + ": unknown success kind \"" + task.success_kind + "\"");
  SuccessReport report = kind->evaluate(run.trajectory, task);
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
