#pragma once
// A sampled obligation about the task's runs: the executor over the task's duration from the task's initial state
// (exactly) and from the samples of its initial-state set, each run judged by another property than the success
// criterion (actuator_limits: the joints' limits; collision_free: the clearance). It draws task_success's samples
// with task_success's count and confidence (a task file may set its own), so that each run is simulated once per
// certification (CertificationContext::run_from) and every claim is made on the same i.i.d. states, drawn, like
// task_success's, from the run set (the initial-state set times the task's scene uncertainty ranges).

#include "exec/obligations/registry.h"
#include "exec/sampled_obligation.h"

namespace mcv::exec {

class TaskRunObligation : public SampledObligation {
 public:
  bool has_horizon() const override { return false; }
  bool checks_initial_state() const override { return true; }
  bool draws_scene() const override { return true; }
  const char* sample_stream() const override { return "task_success"; }
  ObligationSettings defaults(const TaskSpec& task) const override {
    return task.obligations.count("task_success") ? task.obligations.at("task_success")
                                                  : task_success_obligation().defaults(task);
  }
};

}  // namespace mcv::exec
