#include "controllers/path_controllers.h"

#include <algorithm>
#include <cmath>

#include "controllers/model_templates.h"
#include "controllers/pose_math.h"
#include "core/error.h"
#include "models/spatial.h"

namespace mcv::controllers {
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;

const char* kName = "CartesianInterpolationController";

std::string arg(const std::string& name) { return std::string(kName) + ": argument \"" + name + "\""; }

ControllerMaker make_interpolation(const TemplateArguments& a) {
  CartesianPath p;
  p.duration = a.number("duration");
  const bool arc = a.has("center") || a.has("start_pose") || a.has("angle");
  require(arc != a.has("waypoints"), std::string(kName) +
                                         ": give either waypoints (k x 6 poses) or an arc (center, start_pose, "
                                         "angle), not both and not neither");
  if (arc) {
    const Eigen::VectorXd c = a.vector("center"), s = a.vector("start_pose");
    const Eigen::VectorXd ax = a.vector("axis", Eigen::Vector3d::UnitZ());
    require(c.size() == 3, arg("center") + " has " + std::to_string(c.size()) + " entries, expected 3");
    require(s.size() == 6, arg("start_pose") + " has " + std::to_string(s.size()) + " entries, expected 6");
    require(ax.size() == 3, arg("axis") + " has " + std::to_string(ax.size()) + " entries, expected 3");
    p.center = c;
    p.start_pose = s;
    p.axis = ax;
    p.angle = a.number("angle");
  } else {
    p.waypoints = a.matrix("waypoints");
  }
  p.start_time = a.number("start_time", 0.0);
  if (a.has("profile")) p.profile = a.string("profile");
  if (a.has("knot_times")) p.knot_times = a.vector("knot_times");
  return [=] { return std::make_unique<CartesianInterpolationController>(p); };
}

// s(tau) and ds/dtau of a profile on [0, 1].
void profile_value(const std::string& profile, double tau, double& s, double& ds) {
  if (profile == "linear") {
    s = tau;
    ds = 1.0;
  } else if (profile == "cosine") {
    s = 0.5 * (1.0 - std::cos(M_PI * tau));
    ds = 0.5 * M_PI * std::sin(M_PI * tau);
  } else {  // minimum_jerk (the constructor admits nothing else)
    const double t2 = tau * tau;
    s = t2 * tau * (10.0 - 15.0 * tau + 6.0 * t2);
    ds = 30.0 * t2 * (1.0 - 2.0 * tau + t2);
  }
}

// The knots' rates: zero at both ends, inside the weighted harmonic mean of the neighbouring slopes (Fritsch and
// Butland), which keeps the interpolation monotone.
Eigen::VectorXd knot_rates(const Eigen::VectorXd& t) {
  const Eigen::Index m = t.size() - 1;
  Eigen::VectorXd d = Eigen::VectorXd::Zero(t.size());
  for (Eigen::Index k = 1; k < m; ++k) {
    const double h0 = t[k] - t[k - 1], h1 = t[k + 1] - t[k];
    const double s0 = 1.0 / (static_cast<double>(m) * h0), s1 = 1.0 / (static_cast<double>(m) * h1);
    const double w0 = 2.0 * h1 + h0, w1 = h1 + 2.0 * h0;
    d[k] = (w0 + w1) / (w0 / s0 + w1 / s1);
  }
  return d;
}

// Progress and rate at time u in [0, duration] of the knots' Hermite interpolation.
void knot_value(const Eigen::VectorXd& t, const Eigen::VectorXd& d, double u, double& s, double& s_dot) {
  const Eigen::Index m = t.size() - 1;
  Eigen::Index k = 0;
  while (k + 1 < m && u >= t[k + 1]) ++k;
  const double h = t[k + 1] - t[k], x = std::clamp((u - t[k]) / h, 0.0, 1.0);
  const double y0 = static_cast<double>(k) / static_cast<double>(m), y1 = static_cast<double>(k + 1) / static_cast<double>(m);
  const double x2 = x * x, x3 = x2 * x;
  s = (2 * x3 - 3 * x2 + 1) * y0 + (x3 - 2 * x2 + x) * h * d[k] + (-2 * x3 + 3 * x2) * y1 + (x3 - x2) * h * d[k + 1];
  s_dot = ((6 * x2 - 6 * x) * (y0 - y1)) / h + (3 * x2 - 4 * x + 1) * d[k] + (3 * x2 - 2 * x) * d[k + 1];
}

Vector6d pose_of(const Eigen::Matrix3d& R, const Eigen::Vector3d& p) {
  Vector6d x;
  x << models::rotation_to_rpy(R), p;
  return x;
}

}  // namespace

CartesianInterpolationController::CartesianInterpolationController(const CartesianPath& path) : path_(path) {
  arc_ = path_.waypoints.size() == 0;
  if (arc_) {
    require(path_.center.allFinite() && path_.start_pose.allFinite() && std::isfinite(path_.angle),
            std::string(kName) + ": center, start_pose and angle must be finite");
    require(path_.axis.allFinite() && path_.axis.norm() > 1e-9, arg("axis") + " must be a non-zero finite vector");
    path_.axis.normalize();
  } else {
    require(path_.waypoints.cols() == 6 && path_.waypoints.rows() >= 2,
            arg("waypoints") + " is " + std::to_string(path_.waypoints.rows()) + " x " +
                std::to_string(path_.waypoints.cols()) + ", expected k x 6 with k >= 2 (poses [roll, pitch, yaw, "
                                                         "x, y, z], one a row)");
    require(path_.waypoints.allFinite(), arg("waypoints") + " must be finite");
  }
  require(std::isfinite(path_.duration) && path_.duration > 0.0,
          arg("duration") + " must be a positive time in s, got " + std::to_string(path_.duration));
  require(std::isfinite(path_.start_time) && path_.start_time >= 0.0,
          arg("start_time") + " must be a non-negative time in s, got " + std::to_string(path_.start_time));
  require(path_.profile == "linear" || path_.profile == "cosine" || path_.profile == "minimum_jerk" ||
              path_.profile == "knots",
          arg("profile") + " must be one of linear, cosine, minimum_jerk, knots, got \"" + path_.profile + "\"");
  if (path_.profile != "knots") {
    require(path_.knot_times.size() == 0, arg("knot_times") + " belongs to profile \"knots\" only");
    return;
  }
  const Eigen::VectorXd& t = path_.knot_times;
  bool increasing = t.size() >= 2 && t.allFinite();
  for (Eigen::Index k = 1; increasing && k < t.size(); ++k) increasing = t[k] > t[k - 1];
  require(increasing && t[0] == 0.0 && std::abs(t[t.size() - 1] - path_.duration) <= 1e-9 * path_.duration,
          arg("knot_times") + " must be 2 or more increasing times in s from 0 to duration (" +
              std::to_string(path_.duration) + ") for profile \"knots\"");
  knot_rates_ = knot_rates(t);
}

const TemplateInfo& CartesianInterpolationController::template_info() {
  static const TemplateInfo info = [] {
    TemplateInfo t;
    t.name = kName;
    t.description =
        "A pose path of the end effector over time, as a task controller with no inputs: through waypoints "
        "(straight segments, shortest rotations, equal progress per segment) or on an arc about an axis through "
        "a center (the start pose turned by angle * progress, e.g. a door handle about an estimated hinge). The "
        "progress s(t) follows the speed profile from 0 at start_time to 1 at start_time + duration and holds "
        "the end poses outside that interval; the twist is the path's exact time derivative. Feed pose and "
        "twist to a tracking controller's target_pose and target_twist.";
    // Only duration is always required; the path is either waypoints or the arc's center, start_pose and angle
    // (the factory checks that exactly one of the two is given).
    t.arguments = {
        {"duration", "float", "", "", "s, from progress 0 to 1"},
        {"waypoints", "matrix", "k x 6", "none (an arc)",
         "poses [roll, pitch, yaw, x, y, z], one a row, k >= 2; or give the arc's center, start_pose and angle"},
        {"center", "vector", "3", "none (waypoints)", "arc: a point on the rotation axis, world frame, m"},
        {"start_pose", "vector", "6", "none (waypoints)", "arc: the pose at progress 0 [roll, pitch, yaw, x, y, z]"},
        {"angle", "float", "", "none (waypoints)", "arc: total turn at progress 1, rad, right-handed about axis"},
        {"axis", "vector", "3", "[0, 0, 1]", "arc: the rotation axis direction, world frame"},
        {"start_time", "float", "", "0", "s, the path holds its first pose until then"},
        {"profile", "string", "", "\"minimum_jerk\"",
         "linear | cosine | minimum_jerk (zero speed at both ends) | knots (progress k / m at knot_times[k], "
         "monotone cubic between them, zero speed at both ends)"},
        {"knot_times", "vector", "m + 1", "none", "profile knots: s after start_time, increasing from 0 to duration"}};
    t.inputs = {{"time", "1", "the path's clock, s (the measured time when unwired)", true}};
    t.outputs = {{"pose", "6", "[roll, pitch, yaw, x, y, z] target pose at the measured time"},
                 {"twist", "6", "[wx, wy, wz, vx, vy, vz] its time derivative"},
                 {"progress", "1", "s in [0, 1]"}};
    t.model_kind = "none";
    t.obligations = {"interface"};
    t.factory = ControllerFactory(make_interpolation);
    return t;
  }();
  return info;
}

std::vector<ResolvedPort> CartesianInterpolationController::output_ports() const {
  return {{"pose", 6, false}, {"twist", 6, false}, {"progress", 1, false}};
}

void CartesianInterpolationController::progress(double t, double& s, double& s_dot) const {
  const double tau = (t - path_.start_time) / path_.duration;
  if (!(tau > 0.0)) {
    s = 0.0;
    s_dot = 0.0;
  } else if (tau >= 1.0) {
    s = 1.0;
    s_dot = 0.0;
  } else if (path_.profile == "knots") {
    knot_value(path_.knot_times, knot_rates_, t - path_.start_time, s, s_dot);
  } else {
    double ds = 0.0;
    profile_value(path_.profile, tau, s, ds);
    s_dot = ds / path_.duration;
  }
}

void CartesianInterpolationController::pose_at(double s, double s_dot, Vector6d& pose, Vector6d& twist) const {
  if (arc_) {
    const Eigen::Matrix3d Rs = Eigen::AngleAxisd(path_.angle * s, path_.axis).toRotationMatrix();
    const Eigen::Vector3d p0 = path_.start_pose.tail<3>();
    const Eigen::Vector3d p = path_.center + Rs * (p0 - path_.center);
    const Eigen::Vector3d w = path_.angle * s_dot * path_.axis;
    pose = pose_of(Rs * rotation_from_rpy(path_.start_pose[0], path_.start_pose[1], path_.start_pose[2]), p);
    twist << w, w.cross(p - path_.center);
    return;
  }
  const Eigen::Index segments = path_.waypoints.rows() - 1;
  const double u = s * static_cast<double>(segments);
  const Eigen::Index i = std::min<Eigen::Index>(static_cast<Eigen::Index>(std::floor(u)), segments - 1);
  const double sigma = u - static_cast<double>(i), sigma_dot = static_cast<double>(segments) * s_dot;
  const Vector6d a = path_.waypoints.row(i).transpose(), b = path_.waypoints.row(i + 1).transpose();
  const Eigen::Matrix3d Ra = rotation_from_rpy(a[0], a[1], a[2]);
  const Eigen::Vector3d omega = orientation_error(rotation_from_rpy(b[0], b[1], b[2]), Ra);  // Rb = exp(omega) Ra
  const double turn = omega.norm();
  const Eigen::Matrix3d R =
      turn > 0.0 ? Eigen::Matrix3d(Eigen::AngleAxisd(sigma * turn, omega / turn).toRotationMatrix() * Ra) : Ra;
  pose = pose_of(R, a.tail<3>() + sigma * (b.tail<3>() - a.tail<3>()));
  twist << omega * sigma_dot, (b.tail<3>() - a.tail<3>()) * sigma_dot;
}

ControllerOutput CartesianInterpolationController::compute(const models::Measurements& y, const PortValues& inputs,
                                                           const Eigen::VectorXd& state, ControllerWorkspace*) const {
  check_inputs(inputs);
  const auto clock = inputs.find("time");
  const double t = clock == inputs.end() ? y.time : clock->second[0];
  require(std::isfinite(t), std::string(kName) + ": the path's time is not finite");
  double s = 0.0, s_dot = 0.0;
  progress(t, s, s_dot);
  Vector6d pose, twist;
  pose_at(s, s_dot, pose, twist);
  ControllerOutput out;
  out.outputs["pose"] = pose;
  out.outputs["twist"] = twist;
  out.outputs["progress"] = Eigen::VectorXd::Constant(1, s);
  out.next_state = state;
  return out;
}

}  // namespace mcv::controllers
