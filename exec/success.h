#pragma once
// Machine-checkable success criteria of tasks, evaluated on a recorded trajectory.

#include <string>
#include <vector>

#include "core/io.h"
#include "exec/executor.h"

namespace mcv::exec {

// Balance (tasks/balance.yaml): the pole settles and stays upright while the end effector holds its pose.
// Deviations are measured from the first sample's end-effector pose; "settle" means |angle| < angle_tolerance
// from some time <= settle_time to the end of the run.
struct BalanceCriterion {
  std::string pole_joint = "PolePin";
  double angle_tolerance = 0.02;          // rad
  double settle_time = 3.0;               // s after the start
  double ee_xz_tolerance = 0.01;          // m, max |x - x0| and |z - z0| over the run
  double ee_orientation_tolerance = 0.02; // rad, max angle between R(t) and R(0) over the run
  double ee_y_max_deviation = 0.08;       // m, max |y - y0| over the run (the cart's travel)
  double ee_y_final_tolerance = 0.01;     // m, |y - y0| at the last sample
  double min_duration = 0.0;              // s: the run must cover at least this long (0: any)
};

struct CriterionCheck {
  std::string name;      // e.g. "pole_settled", "ee_x"
  bool passed = false;
  double value = 0.0;    // the measured quantity
  double threshold = 0.0;
  std::string detail;    // human-readable, with units
};

enum class SuccessStatus { kSucceeded, kFailed };
const char* to_string(SuccessStatus s);  // "succeeded" | "failed"

struct SuccessReport {
  SuccessStatus status = SuccessStatus::kFailed;
  std::vector<CriterionCheck> checks;
  Json to_json() const;                  // {"status", "checks": [{"name", "passed", "value", "threshold", "detail"}]}
  std::string summary() const;           // one line per check
};

// Throws mcv::InputError when the trajectory is empty or lacks the pole joint.
SuccessReport evaluate_balance(const Trajectory& trajectory, const BalanceCriterion& criterion);

}  // namespace mcv::exec
