// task_success: runs of the certified closed loop, from states sampled in the task's initial-state set (arm and
// object joints, positions and rates; with the task's scene uncertainty, each on a scene drawn from its ranges), meet the task's success criterion over the task's duration: the executor
// at the task's control rate on the Simbody plant, exactly as the gated run, then exec::evaluate_task. Catches a
// design that is stable about the wrong target, which the stability obligations cannot see.

#include <algorithm>

#include "exec/obligations/registry.h"
#include "exec/sampled_obligation.h"
#include "exec/task_run.h"

namespace mcv::exec {
namespace {

struct RunWorker final : SampleWorker {
  explicit RunWorker(const models::PlantSpec& spec) : plant(spec) {}
  models::Plant plant;
};

class TaskSuccessClaim final : public SampledClaim {
 public:
  explicit TaskSuccessClaim(const CertificationContext& c) : c_(c) {
    settings["criterion"] = c.task.success_kind;
    settings["method"] = "executor runs of the task's duration from each sample, success criterion evaluated";
  }
  std::unique_ptr<SampleWorker> make_worker() const override { return std::make_unique<RunWorker>(c_.spec); }
  std::string claim_text() const override { return "every sampled run meets the task's success criterion"; }

  // value: the worst ratio value / threshold over the criterion's checks (a pass has every check passed).
  SampleOutcome evaluate(SampleWorker& w, const Eigen::VectorXd& x0) const override {
    SampleOutcome o;
    const std::shared_ptr<const RunResult> shared = c_.run_from(static_cast<RunWorker&>(w).plant, x0);
    const RunResult& run = *shared;
    const SuccessReport report = evaluate_task(run, *c_.task_of(x0));  // on the sample's scene
    o.passed = report.status == SuccessStatus::kSucceeded;
    for (const CriterionCheck& k : report.checks) {
      if (k.threshold > 0.0) o.value = std::max(o.value, k.value / k.threshold);
      if (!k.passed && o.what.empty()) {
        o.what = "the run fails the success check " + k.name + ": " + k.detail;
        o.time = run.end_time;
      }
    }
    if (!run.trajectory.samples.empty()) {
      const TrajectorySample& last = run.trajectory.samples.back();
      o.state.resize(last.q.size() + last.qdot.size());
      o.state << last.q, last.qdot;
    }
    return o;
  }

 private:
  const CertificationContext& c_;
};

class TaskSuccessObligation final : public SampledObligation {
 public:
  const char* name() const override { return "task_success"; }
  const char* summary() const override {
    return "the run of the certified loop from the task's initial state and runs from i.i.d. uniform samples of "
           "the task's initial-state set meet the task's success criterion over its duration (the first exactly, "
           "the rest a PAC bound for that distribution, not every state)";
  }
  bool has_horizon() const override { return false; }
  // The gated run starts at the task's initial state, which may sit on the set's boundary (balance: the pole's
  // 0.1 rad start is the edge of its [-0.1, 0.1] range): a marginal design can pass every i.i.d. sample and fail
  // there (bench verifier found two such gains faults), so that run is checked too.
  bool checks_initial_state() const override { return true; }
  bool draws_scene() const override { return true; }
  ObligationSettings defaults(const TaskSpec& task) const override {
    ObligationSettings s = SampledObligation::defaults(task);
    s.samples = 30;
    return s;
  }

 protected:
  std::unique_ptr<SampledClaim> prepare(const CertificationContext& c, std::string&) const override {
    return std::make_unique<TaskSuccessClaim>(c);
  }
};

}  // namespace

const ObligationProcedure& task_success_obligation() {
  static const TaskSuccessObligation o;
  return o;
}

}  // namespace mcv::exec
