// collision_free: runs of the certified closed loop over the task's duration, from the task's initial state
// (exactly, re-simulated by every check) and from i.i.d. samples of its initial-state set (a PAC bound), keep
// every distance between the arm's link capsules (and the carried object while held) and the scene's obstacles
// at or above the task's clearance d_min in continuous time, between the control ticks as well as at them: the
// executor's run on the Simbody plant, then the clearance check of the pick_and_place success kind
// (exec::run_clearance, geometry::SceneCollision::check_run: tick distances, the attach/detach rule, conservative
// advancement between ticks on the links' interpolated motion). The value of a run is its clearance shortfall
// d_min - d in m, d the first violation's distance when there is one, else the smallest distance at the ticks
// (a pass has no violation, so value <= 0). A violation names the link, the obstacle, the time and the distance.
// Brought by the pick_and_place success kind, whose clearance it uses. The scene is the task's own one, or, when
// the task declares scene uncertainty (TaskSpec::uncertainty), each sample's (drawn with its initial state; the
// run and the clearance check on that scene).

#include <algorithm>
#include <optional>

#include "core/format.h"
#include "exec/obligations/registry.h"
#include "exec/obligations/task_run_obligation.h"
#include "exec/sampled_obligation.h"
#include "exec/task_run.h"

namespace mcv::exec {
namespace {

struct ClearanceWorker final : SampleWorker {
  explicit ClearanceWorker(const models::PlantSpec& spec) : plant(spec), kinematics(spec), scene(kinematics) {}
  models::Plant plant;       // the run's
  models::Plant kinematics;  // the clearance check's (its state is changed)
  geometry::SceneCollision scene;
};

// The recorded state at the last tick at or before t (the first tick when none).
Eigen::VectorXd state_at(const Trajectory& trajectory, double t) {
  const TrajectorySample* at = &trajectory.samples.front();
  for (const TrajectorySample& s : trajectory.samples) {
    if (s.time > t) break;
    at = &s;
  }
  Eigen::VectorXd x(at->q.size() + at->qdot.size());
  x << at->q, at->qdot;
  return x;
}

class ClearanceClaim final : public SampledClaim {
 public:
  ClearanceClaim(const CertificationContext& c, double clearance) : c_(c), clearance_(clearance) {
    settings["clearance"] = clearance;
    settings["method"] = "executor runs of the task's duration from each sample; every link capsule (and the "
                         "carried object while held) against every obstacle of the sample's scene, at the "
                         "ticks and between them (conservative advancement on the links' interpolated motion)";
  }
  std::unique_ptr<SampleWorker> make_worker() const override {
    return std::make_unique<ClearanceWorker>(c_.spec);
  }
  std::string claim_text() const override {
    return "every sampled run keeps every capsule-obstacle distance >= " + format_number(clearance_) +
           " m in continuous time";
  }

  SampleOutcome evaluate(SampleWorker& w, const Eigen::VectorXd& x0) const override {
    auto& worker = static_cast<ClearanceWorker&>(w);
    const std::shared_ptr<const RunResult> shared = c_.run_from(worker.plant, x0);
    const RunResult& run = *shared;
    SampleOutcome o;
    if (run.trajectory.samples.empty()) {
      o.evaluated = false;
      o.what = "the run recorded no tick: " + run.message;
      return o;
    }
    // The sample's own scene when it draws uncertain scene values (CertificationContext::task_of), else the
    // worker's nominal one.
    const std::shared_ptr<const TaskSpec> task = c_.task_of(x0);
    std::optional<ClearanceWorker> own;
    if (task.get() != &c_.task) own.emplace(task->plant_spec());
    ClearanceWorker& at = own ? *own : worker;
    const geometry::RunClearance r = run_clearance(at.kinematics, at.scene, run.trajectory, clearance_);
    o.passed = !r.violated;
    o.value = clearance_ - (r.violated ? r.violation_distance : r.min_distance);
    o.time = r.violated ? r.violation_time : r.min_time;
    o.state = state_at(run.trajectory, o.time);
    if (r.violated)
      o.what = "clearance violated: " + clearance_violation_text(r, clearance_);
    else if (run.status != RunStatus::kCompleted)
      // A run that stops early has not shown the clearance over the duration: neither a pass nor a violation.
      o.passed = false, o.evaluated = false, o.what = "the run did not complete: " + run.message;
    return o;
  }

 private:
  const CertificationContext& c_;
  double clearance_;
};

class CollisionFreeObligation final : public TaskRunObligation {
 public:
  const char* name() const override { return "collision_free"; }
  const char* summary() const override {
    return "runs of the certified loop from the task's initial state and from i.i.d. uniform samples of the "
           "initial-state set keep every link capsule (and the carried object while held) at least the task's "
           "clearance from every obstacle of the nominal scene in continuous time over the task's duration (the "
           "first exactly, the rest a PAC bound); obstacle positions are the task's, not a range";
  }

 protected:
  std::unique_ptr<SampledClaim> prepare(const CertificationContext& c, std::string& problem) const override {
    if (c.task.success_kind != "pick_and_place") {
      problem = "the task states no clearance (success kind " + c.task.success_kind + ", not pick_and_place)";
      return nullptr;
    }
    const models::Plant plant(c.spec);
    if (!geometry::SceneCollision(plant).has_obstacles()) {
      problem = "the task's scene has no collision obstacles";
      return nullptr;
    }
    return std::make_unique<ClearanceClaim>(c, c.task.pick_and_place.clearance);
  }
};

}  // namespace

const ObligationProcedure& collision_free_obligation() {
  static const CollisionFreeObligation o;
  return o;
}

}  // namespace mcv::exec
