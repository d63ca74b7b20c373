#include "exec/success.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "controllers/pose_math.h"
#include "core/error.h"

namespace mcv::exec {
namespace {

CriterionCheck check(const std::string& name, double value, double threshold, const std::string& what) {
  CriterionCheck c;
  c.name = name;
  c.value = value;
  c.threshold = threshold;
  c.passed = std::isfinite(value) && value <= threshold;
  std::ostringstream s;
  s << what << " = " << value << " (limit " << threshold << ")";
  c.detail = s.str();
  return c;
}

}  // namespace

const char* to_string(SuccessStatus s) { return s == SuccessStatus::kSucceeded ? "succeeded" : "failed"; }

Json SuccessReport::to_json() const {
  Json list = Json::array();
  for (const auto& c : checks) {
    list.push_back({{"name", c.name}, {"passed", c.passed}, {"value", std::isfinite(c.value) ? Json(c.value) : Json()},
                    {"threshold", c.threshold}, {"detail", c.detail}});
  }
  return {{"status", to_string(status)}, {"checks", list}};
}

std::string SuccessReport::summary() const {
  std::ostringstream s;
  s << to_string(status) << "\n";
  for (const auto& c : checks) s << "  [" << (c.passed ? "pass" : "FAIL") << "] " << c.name << ": " << c.detail << "\n";
  return s.str();
}

SuccessReport evaluate_balance(const Trajectory& trajectory, const BalanceCriterion& criterion) {
  require(!trajectory.samples.empty(), "evaluate_balance: the trajectory is empty");
  const auto it = std::find(trajectory.joint_names.begin(), trajectory.joint_names.end(), criterion.pole_joint);
  require(it != trajectory.joint_names.end(),
          "evaluate_balance: the trajectory has no joint \"" + criterion.pole_joint + "\"");
  const auto pole = static_cast<Eigen::Index>(it - trajectory.joint_names.begin());

  const auto& samples = trajectory.samples;
  const models::Vector6d& start = samples.front().ee_pose;
  const Eigen::Matrix3d R0 = controllers::rotation_from_rpy(start[0], start[1], start[2]);
  const double t0 = samples.front().time;

  // Settling time: just after the last sample with |angle| >= tolerance (t0 if there is none).
  double settled_at = t0;
  double max_x = 0, max_y = 0, max_z = 0, max_rot = 0;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const TrajectorySample& s = samples[k];
    if (!(std::abs(s.q[pole]) < criterion.angle_tolerance)) {
      settled_at = k + 1 < samples.size() ? samples[k + 1].time : INFINITY;
    }
    const double dx = std::abs(s.ee_pose[3] - start[3]), dy = std::abs(s.ee_pose[4] - start[4]),
                 dz = std::abs(s.ee_pose[5] - start[5]);
    const double rot =
        controllers::orientation_error(controllers::rotation_from_rpy(s.ee_pose[0], s.ee_pose[1], s.ee_pose[2]), R0)
            .norm();
    // NaN-aware maxima: a non-finite sample makes the check fail.
    max_x = std::isnan(dx) || dx > max_x ? dx : max_x;
    max_y = std::isnan(dy) || dy > max_y ? dy : max_y;
    max_z = std::isnan(dz) || dz > max_z ? dz : max_z;
    max_rot = std::isnan(rot) || rot > max_rot ? rot : max_rot;
  }
  const double covered = samples.back().time - t0 + trajectory.control_period;
  const double final_y = std::abs(samples.back().ee_pose[4] - start[4]);

  SuccessReport report;
  report.checks.push_back(check("duration_shortfall", std::max(0.0, criterion.min_duration - covered), 0.0,
                                "seconds missing from the required run length"));
  report.checks.push_back(
      check("pole_settled", settled_at - t0, criterion.settle_time,
            "time after which |" + criterion.pole_joint + "| < " + std::to_string(criterion.angle_tolerance) +
                " rad holds to the end, s"));
  report.checks.push_back(check("ee_x", max_x, criterion.ee_xz_tolerance, "max |x - x0|, m"));
  report.checks.push_back(check("ee_z", max_z, criterion.ee_xz_tolerance, "max |z - z0|, m"));
  report.checks.push_back(
      check("ee_orientation", max_rot, criterion.ee_orientation_tolerance, "max rotation from the start, rad"));
  report.checks.push_back(check("ee_y_travel", max_y, criterion.ee_y_max_deviation, "max |y - y0|, m"));
  report.checks.push_back(check("ee_y_final", final_y, criterion.ee_y_final_tolerance, "final |y - y0|, m"));
  const bool ok = std::all_of(report.checks.begin(), report.checks.end(), [](const auto& c) { return c.passed; });
  report.status = ok ? SuccessStatus::kSucceeded : SuccessStatus::kFailed;
  return report;
}

}  // namespace mcv::exec
