#include "exec/obligations/safe_set_boundary.h"

#include <algorithm>
#include <cmath>

#include "core/format.h"

namespace mcv::exec {
namespace {

double uniform01(Rng& rng) { return std::generate_canonical<double, 53>(rng); }

}  // namespace

BoundarySet::BoundarySet(const controllers::SafeController& c, const models::Plant& plant, bool carries,
                         bool count_carrying)
    : c_(c), carries_(carries && count_carrying), n_(plant.n_arm()), ws_(c.make_workspace()) {
  lo_.resize(2 * n_ + 1);
  hi_.resize(2 * n_ + 1);
  for (int i = 0; i < n_; ++i) {
    const models::JointInfo& j = plant.joints()[static_cast<std::size_t>(i)];
    const bool limited = std::isfinite(j.lower) && std::isfinite(j.upper);
    lo_[i] = limited ? j.lower : -M_PI;
    hi_[i] = limited ? j.upper : M_PI;
    hi_[n_ + i] = kVelocityFraction * j.velocity_limit;
    lo_[n_ + i] = -hi_[n_ + i];
  }
  lo_[2 * n_] = 0.0;
  hi_[2 * n_] = carries_ ? 1.0 : 0.0;
  for (int i = 0; i < n_; ++i) coordinates_.push_back(plant.joints()[static_cast<std::size_t>(i)].name);
  for (int i = 0; i < n_; ++i) coordinates_.push_back(plant.joints()[static_cast<std::size_t>(i)].name + "_rate");
  coordinates_.push_back("carrying");
}

double BoundarySet::margin(const double* x) const {
  const double box = box_margin(x);
  if (box < 0.0) return box;
  double distance = INFINITY;
  const double phi = max_phi(x, &distance);
  return std::min({phi + c_.options().margin, -phi, distance});
}

void BoundarySet::sample(Rng& rng, double* x) const {
  for (int draw = 0; draw < kMaxDraws; ++draw) {
    for (int i = 0; i < 2 * n_; ++i) x[i] = lo_[i] + (hi_[i] - lo_[i]) * uniform01(rng);
    x[2 * n_] = carries_ && uniform01(rng) < 0.5 ? 1.0 : 0.0;
    double distance = INFINITY;
    const double phi = max_phi(x, &distance);
    if (phi <= 0.0 && phi >= -c_.options().margin && distance >= 0.0) return;
  }
  std::fill(x, x + dimension(), NAN);
}

std::unique_ptr<verify::Set> BoundarySet::clone() const {
  return std::make_unique<BoundarySet>(c_, *c_.model().make_plant(), carries_, true);
}

Json BoundarySet::to_json() const {
  return {{"kind", "the SafeController's safe-set boundary layer -margin <= max phi <= 0 with no capsule inside an "
                   "obstacle (every distance >= 0) within this box (rates "
                   "within " + format_number(kVelocityFraction) + " of the velocity limits" +
                   (carries_ ? ", carrying 0 or 1 equally likely" : ", not carrying") + "), uniform by rejection"},
          {"coordinates", coordinates_},
          {"lower", std::vector<double>(lo_.data(), lo_.data() + lo_.size())},
          {"upper", std::vector<double>(hi_.data(), hi_.data() + hi_.size())},
          {"margin", c_.options().margin}};
}

double BoundarySet::box_margin(const double* x) const {
  double m = INFINITY;
  for (int i = 0; i < dimension(); ++i) m = std::min({m, x[i] - lo_[i], hi_[i] - x[i]});
  return m;
}

double BoundarySet::max_phi(const double* x, double* min_distance) const {
  const Eigen::Map<const Eigen::VectorXd> q(x, n_), qdot(x + n_, n_);
  const std::lock_guard<std::mutex> lock(mutex_);
  return c_.max_phi_at(q, qdot, x[2 * n_] > 0.5, ws_.get(), min_distance);
}

const controllers::SafeController* safe_controller_of(const CertificationContext& c, std::string& problem) {
  const auto* safe = dynamic_cast<const controllers::SafeController*>(&c.design.system->tracking_controller());
  if (safe == nullptr)
    problem = "the tracking controller is not a SafeController (it is " +
              c.design.system->tracking_controller().info().name + ")";
  return safe;
}

SampleOutcome undrawn_boundary_state() {
  SampleOutcome o;
  o.evaluated = false;
  o.what = "no boundary state was drawn in " + std::to_string(kMaxDraws) + " rejection draws";
  return o;
}

}  // namespace mcv::exec
