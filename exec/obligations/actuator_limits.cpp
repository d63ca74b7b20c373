// actuator_limits: runs of the certified closed loop over the task's duration, from the task's initial state
// (exactly) and from i.i.d. samples of its initial-state set (a PAC bound), keep every arm joint inside the robot's
// URDF limits at every control tick: |qdot_i| <= velocity limit_i and lower_i <= q_i <= upper_i (continuous joints
// have no position limit). The value of a run is its worst usage max_i,t max(|qdot_i| / vmax_i, position usage_i),
// position usage = |q_i - mid_i| / half range_i, so a pass is a value <= 1. Torques are not part of the claim: every
// arm controller clips its output at the effort limits (controllers/arm_controllers.h, tested there), so the
// applied torque is within them by construction; a run's saturated ticks are the task criterion's business.
// Brought by every arm skill's success kind (balance, open_door, pick_and_place): a design that drives a joint past its limit is stopped by the robot (the bridge's
// robot-side velocity limit) or damages it, whatever its stability proofs say.

#include <algorithm>
#include <cmath>

#include "core/format.h"
#include "exec/obligations/registry.h"
#include "exec/obligations/task_run_obligation.h"
#include "exec/sampled_obligation.h"
#include "exec/task_run.h"

namespace mcv::exec {
namespace {

struct LimitsWorker final : SampleWorker {
  explicit LimitsWorker(const models::PlantSpec& spec) : plant(spec) {}
  models::Plant plant;
};

// The worst usage of a limit over a trajectory, and where.
struct Usage {
  double value = 0.0;
  double time = 0.0;
  std::string what;
  Eigen::VectorXd state;
};

void consider(Usage& u, double value, const TrajectorySample& s, const std::string& what) {
  if (!(value <= u.value)) {  // NaN counts as the worst
    u.value = std::isnan(value) ? INFINITY : value;
    u.time = s.time;
    u.what = what;
    u.state.resize(s.q.size() + s.qdot.size());
    u.state << s.q, s.qdot;
  }
}

Usage worst_usage(const Trajectory& trajectory, const std::vector<models::JointInfo>& joints) {
  Usage u;
  for (const TrajectorySample& s : trajectory.samples) {
    for (int i = 0; i < trajectory.n_arm; ++i) {
      const models::JointInfo& j = joints[static_cast<std::size_t>(i)];
      consider(u, std::abs(s.qdot[i]) / j.velocity_limit, s,
               j.name + " at " + format_number(s.qdot[i], 4) + " rad/s against its velocity limit " +
                   format_number(j.velocity_limit, 5) + " rad/s");
      if (std::isfinite(j.lower) && std::isfinite(j.upper)) {
        const double mid = 0.5 * (j.lower + j.upper), half = 0.5 * (j.upper - j.lower);
        consider(u, std::abs(s.q[i] - mid) / half, s,
                 j.name + " at " + format_number(s.q[i], 5) + " rad against its position limits [" +
                     format_number(j.lower, 5) + ", " + format_number(j.upper, 5) + "] rad");
      }
    }
  }
  return u;
}

class LimitsClaim final : public SampledClaim {
 public:
  explicit LimitsClaim(const CertificationContext& c) : c_(c) {
    settings["method"] = "executor runs of the task's duration from each sample; every arm joint's velocity and "
                         "position against the URDF limits at every control tick";
  }
  std::unique_ptr<SampleWorker> make_worker() const override { return std::make_unique<LimitsWorker>(c_.spec); }
  std::string claim_text() const override {
    return "every sampled run keeps the arm's joint velocities and positions within the robot's limits";
  }

  SampleOutcome evaluate(SampleWorker& w, const Eigen::VectorXd& x0) const override {
    auto& worker = static_cast<LimitsWorker&>(w);
    const std::shared_ptr<const RunResult> shared = c_.run_from(worker.plant, x0);
    const RunResult& run = *shared;
    const Usage u = worst_usage(run.trajectory, worker.plant.joints());
    SampleOutcome o;
    o.value = u.value;
    o.time = u.time;
    o.state = u.state;
    o.passed = u.value <= 1.0;
    if (!o.passed) {
      o.what = "at t = " + format_number(u.time, 4) + " s " + u.what + " (usage " + format_number(u.value, 4) + ")";
    } else if (run.status != RunStatus::kCompleted) {
      // A run that stops early (diverged, budget) has not shown the limits over the duration: not a pass, and
      // not a counterexample either (inconclusive).
      o.passed = false;
      o.evaluated = false;
      o.what = "the run did not complete: " + run.message;
    }
    return o;
  }

 private:
  const CertificationContext& c_;
};

class ActuatorLimitsObligation final : public TaskRunObligation {
 public:
  const char* name() const override { return "actuator_limits"; }
  const char* summary() const override {
    return "runs of the certified loop from the task's initial state and from i.i.d. uniform samples of the "
           "initial-state set keep every arm joint's velocity and position within the URDF limits at every "
           "control tick over the task's duration (the first exactly, the rest a PAC bound); torques are clipped "
           "at the effort limits by the controllers and not part of the claim";
  }

 protected:
  std::unique_ptr<SampledClaim> prepare(const CertificationContext& c, std::string&) const override {
    return std::make_unique<LimitsClaim>(c);
  }
};

}  // namespace

const ObligationProcedure& actuator_limits_obligation() {
  static const ActuatorLimitsObligation o;
  return o;
}

}  // namespace mcv::exec
