#include "verify/sampling.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "core/error.h"
#include "core/format.h"
#include "verify/level_set_cover.h"

namespace mcv::verify {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Volume of the unit ball in R^k.
double unit_ball_volume(int k) { return std::pow(kPi, 0.5 * k) / std::tgamma(0.5 * k + 1.0); }

double uniform01(Rng& rng) { return std::uniform_real_distribution<double>(0.0, 1.0)(rng); }

class Box final : public Set {
 public:
  Box(Eigen::VectorXd lo, Eigen::VectorXd hi) : lo_(std::move(lo)), hi_(std::move(hi)) {}
  int dimension() const override { return static_cast<int>(lo_.size()); }
  double margin(const double* x) const override {
    double inside = std::numeric_limits<double>::infinity();
    double outside2 = 0.0;
    for (Eigen::Index i = 0; i < lo_.size(); ++i) {
      const double below = lo_[i] - x[i], above = x[i] - hi_[i];
      const double out = std::max(below, above);
      if (out > 0.0) outside2 += out * out;
      inside = std::min(inside, -out);
    }
    return outside2 > 0.0 ? -std::sqrt(outside2) : inside;
  }
  void sample(Rng& rng, double* x) const override {
    for (Eigen::Index i = 0; i < lo_.size(); ++i) x[i] = lo_[i] + (hi_[i] - lo_[i]) * uniform01(rng);
  }
  double sampling_volume() const override { return (hi_ - lo_).prod(); }
  bool in_sampling_region(const double* x) const override { return margin(x) >= 0.0; }
  void bounding_box(Eigen::VectorXd& lo, Eigen::VectorXd& hi) const override {
    lo = lo_;
    hi = hi_;
  }
  std::unique_ptr<Set> clone() const override { return std::make_unique<Box>(*this); }
  Json to_json() const override {
    return Json{{"type", "box"}, {"lower", vector_to_json(lo_)}, {"upper", vector_to_json(hi_)}};
  }
  const Eigen::VectorXd& lo() const { return lo_; }
  const Eigen::VectorXd& hi() const { return hi_; }

 private:
  Eigen::VectorXd lo_, hi_;
};

class Ball final : public Set {
 public:
  Ball(Eigen::VectorXd c, double r) : c_(std::move(c)), r_(r) {}
  int dimension() const override { return static_cast<int>(c_.size()); }
  double margin(const double* x) const override {
    return r_ - (Eigen::Map<const Eigen::VectorXd>(x, c_.size()) - c_).norm();
  }
  void sample(Rng& rng, double* x) const override {
    sample_unit_ball(rng, dimension(), x);
    for (Eigen::Index i = 0; i < c_.size(); ++i) x[i] = c_[i] + r_ * x[i];
  }
  double sampling_volume() const override { return unit_ball_volume(dimension()) * std::pow(r_, dimension()); }
  bool in_sampling_region(const double* x) const override { return margin(x) >= 0.0; }
  void bounding_box(Eigen::VectorXd& lo, Eigen::VectorXd& hi) const override {
    lo = c_.array() - r_;
    hi = c_.array() + r_;
  }
  std::unique_ptr<Set> clone() const override { return std::make_unique<Ball>(*this); }
  Json to_json() const override { return Json{{"type", "ball"}, {"center", vector_to_json(c_)}, {"radius", r_}}; }
  const Eigen::VectorXd& center() const { return c_; }
  double radius() const { return r_; }

 private:
  Eigen::VectorXd c_;
  double r_;
};

class Complement final : public Set {
 public:
  Complement(std::unique_ptr<Set> inner, double band) : inner_(std::move(inner)), w_(band) {
    inner_->bounding_box(glo_, ghi_);
    glo_.array() -= w_;
    ghi_.array() += w_;
    volume_ = band_volume();
  }
  Complement(const Complement& o)
      : inner_(o.inner_->clone()), w_(o.w_), glo_(o.glo_), ghi_(o.ghi_), volume_(o.volume_) {}
  int dimension() const override { return inner_->dimension(); }
  double margin(const double* x) const override { return -inner_->margin(x); }
  void sample(Rng& rng, double* x) const override {
    const int n = dimension();
    if (const auto* ball = dynamic_cast<const Ball*>(inner_.get())) {
      // Uniform in the shell r < |x - c| <= r + w: radius^n uniform in (r^n, (r+w)^n].
      sample_unit_ball(rng, n, x);
      Eigen::Map<Eigen::VectorXd> v(x, n);
      const double norm = v.norm();
      if (norm > 0.0) v /= norm;
      const double r = ball->radius(), R = r + w_;
      const double rho =
          std::pow(std::pow(r, n) + uniform01(rng) * (std::pow(R, n) - std::pow(r, n)), 1.0 / n);
      v = ball->center() + rho * v;
      return;
    }
    for (int attempt = 0; attempt < 1000000; ++attempt) {
      for (int i = 0; i < n; ++i) x[i] = glo_[i] + (ghi_[i] - glo_[i]) * uniform01(rng);
      if (in_sampling_region(x)) return;
    }
    throw NumericalError("complement set: could not sample its near-side band");
  }
  double sampling_volume() const override { return volume_; }
  bool in_sampling_region(const double* x) const override {
    const double d = -inner_->margin(x);
    return d > 0.0 && d <= w_;
  }
  void bounding_box(Eigen::VectorXd& lo, Eigen::VectorXd& hi) const override {
    lo = glo_;
    hi = ghi_;
  }
  std::unique_ptr<Set> clone() const override { return std::make_unique<Complement>(*this); }
  Json to_json() const override {
    Json j = inner_->to_json();
    j["complement"] = true;
    j["band"] = w_;
    return j;
  }

 private:
  // Band volume: Steiner's formula for a box (intrinsic volumes are the elementary symmetric polynomials of
  // the edges), the shell for a ball, a fixed-seed Monte Carlo estimate otherwise (only weights unions).
  double band_volume() const {
    const int n = dimension();
    if (const auto* box = dynamic_cast<const Box*>(inner_.get())) {
      const Eigen::VectorXd a = box->hi() - box->lo();
      std::vector<double> e(static_cast<std::size_t>(n) + 1, 0.0);  // elementary symmetric polynomials
      e[0] = 1.0;
      for (int i = 0; i < n; ++i)
        for (int j = i + 1; j >= 1; --j) e[static_cast<std::size_t>(j)] += a[i] * e[static_cast<std::size_t>(j) - 1];
      double v = 0.0;
      for (int j = 0; j < n; ++j) v += e[static_cast<std::size_t>(j)] * unit_ball_volume(n - j) * std::pow(w_, n - j);
      return v;
    }
    if (const auto* ball = dynamic_cast<const Ball*>(inner_.get()))
      return unit_ball_volume(n) * (std::pow(ball->radius() + w_, n) - std::pow(ball->radius(), n));
    Rng rng(0x5EEDu);
    const int M = 20000;
    int hits = 0;
    Eigen::VectorXd x(n);
    for (int k = 0; k < M; ++k) {
      for (int i = 0; i < n; ++i) x[i] = glo_[i] + (ghi_[i] - glo_[i]) * uniform01(rng);
      hits += in_sampling_region(x.data()) ? 1 : 0;
    }
    return (ghi_ - glo_).prod() * std::max(hits, 1) / M;
  }

  std::unique_ptr<Set> inner_;
  double w_;
  Eigen::VectorXd glo_, ghi_;
  double volume_ = 0.0;
};

class Union final : public Set {
 public:
  explicit Union(std::vector<std::unique_ptr<Set>> sets) : sets_(std::move(sets)) {
    for (const auto& s : sets_) cumulative_.push_back((cumulative_.empty() ? 0.0 : cumulative_.back()) + s->sampling_volume());
  }
  Union(const Union& o) : cumulative_(o.cumulative_) {
    for (const auto& s : o.sets_) sets_.push_back(s->clone());
  }
  int dimension() const override { return sets_.front()->dimension(); }
  double margin(const double* x) const override {
    double m = -std::numeric_limits<double>::infinity();
    for (const auto& s : sets_) m = std::max(m, s->margin(x));
    return m;
  }
  void sample(Rng& rng, double* x) const override {
    const double total = cumulative_.back();
    for (int attempt = 0; attempt < 1000000; ++attempt) {
      const double pick = uniform01(rng) * total;
      std::size_t k = static_cast<std::size_t>(
          std::upper_bound(cumulative_.begin(), cumulative_.end(), pick) - cumulative_.begin());
      k = std::min(k, sets_.size() - 1);
      sets_[k]->sample(rng, x);
      int covering = 0;
      for (const auto& s : sets_) covering += s->in_sampling_region(x) ? 1 : 0;
      if (covering <= 1 || uniform01(rng) * covering < 1.0) return;
    }
    throw NumericalError("union set: could not sample");
  }
  double sampling_volume() const override { return cumulative_.back(); }
  bool in_sampling_region(const double* x) const override {
    for (const auto& s : sets_)
      if (s->in_sampling_region(x)) return true;
    return false;
  }
  void bounding_box(Eigen::VectorXd& lo, Eigen::VectorXd& hi) const override {
    sets_.front()->bounding_box(lo, hi);
    Eigen::VectorXd l, h;
    for (const auto& s : sets_) {
      s->bounding_box(l, h);
      lo = lo.cwiseMin(l);
      hi = hi.cwiseMax(h);
    }
  }
  std::unique_ptr<Set> clone() const override { return std::make_unique<Union>(*this); }
  Json to_json() const override {
    Json parts = Json::array();
    for (const auto& s : sets_) parts.push_back(s->to_json());
    return Json{{"type", "union"}, {"sets", parts}};
  }

 private:
  std::vector<std::unique_ptr<Set>> sets_;
  std::vector<double> cumulative_;
};

// {normal . x >= offset}, sampled on its near side {0 <= margin <= band} within a box, exactly, through a
// level-set cover of the margin (linear: its range over a box is exact up to rounding).
class HalfSpace final : public Set {
 public:
  HalfSpace(const Eigen::VectorXd& normal, double offset, double band, Eigen::VectorXd lo, Eigen::VectorXd hi)
      : normal_(normal), offset_(offset), band_(band), lo_(std::move(lo)), hi_(std::move(hi)) {
    const double norm = normal_.norm();
    unit_ = normal_ / norm;
    unit_offset_ = offset_ / norm;
    cover_ = std::make_shared<const LevelSetCover>(margin_function(), *make_box(lo_, hi_), 0.0, band_);
    volume_ = cover_->estimate_set_volume(kVolumeDraws, 0x5EEDu);
  }
  int dimension() const override { return static_cast<int>(unit_.size()); }
  double margin(const double* x) const override {
    return unit_.dot(Eigen::Map<const Eigen::VectorXd>(x, unit_.size())) - unit_offset_;
  }
  void sample(Rng& rng, double* x) const override { cover_->sample(rng, x); }
  double sampling_volume() const override { return volume_; }
  bool in_sampling_region(const double* x) const override { return cover_->accepts(x); }
  void bounding_box(Eigen::VectorXd& lo, Eigen::VectorXd& hi) const override {
    lo = lo_;
    hi = hi_;
  }
  std::unique_ptr<Set> clone() const override { return std::make_unique<HalfSpace>(*this); }
  Json to_json() const override {
    return Json{{"type", "halfspace"}, {"normal", vector_to_json(normal_)}, {"offset", offset_}, {"band", band_},
                {"sampled_within", Json{{"lower", vector_to_json(lo_)}, {"upper", vector_to_json(hi_)}}}};
  }
  bool near_side_meets_box() const { return !cover_->provably_empty(); }

 private:
  static constexpr std::size_t kVolumeDraws = 20000;  // fixed-seed estimate; it only weights unions

  // The margin with its exact range over a box, widened by a relative 1e-12 for the rounding of the dot product.
  ScalarFunction margin_function() const {
    ScalarFunction m;
    m.dimension = dimension();
    const Eigen::VectorXd u = unit_;
    const double c = unit_offset_;
    m.value = [u, c](const double* x) { return u.dot(Eigen::Map<const Eigen::VectorXd>(x, u.size())) - c; };
    m.range = [u, c](const double* lo, const double* hi) {
      double a = -c, b = -c, scale = std::abs(c);
      for (Eigen::Index i = 0; i < u.size(); ++i) {
        const double p = u[i] * lo[i], q = u[i] * hi[i];
        a += std::min(p, q);
        b += std::max(p, q);
        scale += std::max(std::abs(p), std::abs(q));
      }
      const double slack = 1e-12 * scale + std::numeric_limits<double>::min();
      return Range{a - slack, b + slack};
    };
    return m;
  }

  Eigen::VectorXd normal_;
  double offset_, band_;
  Eigen::VectorXd lo_, hi_, unit_;
  double unit_offset_ = 0.0, volume_ = 0.0;
  std::shared_ptr<const LevelSetCover> cover_;  // immutable, shared by clones
};

}  // namespace

std::unique_ptr<Set> make_box(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper) {
  require(lower.size() >= 1 && lower.size() == upper.size(),
          "box: lower and upper must have the same, non-zero size (got " + std::to_string(lower.size()) + " and " +
              std::to_string(upper.size()) + ")");
  require(lower.allFinite() && upper.allFinite(), "box: bounds must be finite");
  for (Eigen::Index i = 0; i < lower.size(); ++i)
    require(lower[i] <= upper[i], "box: empty (lower[" + std::to_string(i) + "] = " + std::to_string(lower[i]) +
                                      " > upper[" + std::to_string(i) + "] = " + std::to_string(upper[i]) + ")");
  return std::make_unique<Box>(lower, upper);
}

std::unique_ptr<Set> make_ball(const Eigen::VectorXd& center, double radius) {
  require(center.size() >= 1 && center.allFinite(), "ball: center must be a non-empty vector of finite numbers");
  require(std::isfinite(radius) && radius > 0.0, "ball: radius must be finite and > 0 (got " + std::to_string(radius) + ")");
  return std::make_unique<Ball>(center, radius);
}

std::unique_ptr<Set> make_complement(std::unique_ptr<Set> inner, double band) {
  require(inner != nullptr, "complement: inner set is null");
  require(std::isfinite(band) && band > 0.0, "complement: band must be finite and > 0");
  require(dynamic_cast<const Complement*>(inner.get()) == nullptr, "complement: the inner set must be bounded");
  return std::make_unique<Complement>(std::move(inner), band);
}

std::unique_ptr<Set> make_union(std::vector<std::unique_ptr<Set>> sets) {
  require(!sets.empty(), "union: needs at least one set");
  for (const auto& s : sets) {
    require(s != nullptr, "union: a member set is null");
    require(s->dimension() == sets.front()->dimension(), "union: member sets have different dimensions");
  }
  return std::make_unique<Union>(std::move(sets));
}

std::unique_ptr<Set> make_halfspace(const Eigen::VectorXd& normal, double offset, double band,
                                    const Eigen::VectorXd& box_lower, const Eigen::VectorXd& box_upper) {
  require(normal.size() >= 1 && normal.allFinite() && normal.norm() > 0.0,
          "halfspace: normal must be a non-zero vector of finite numbers");
  require(std::isfinite(offset), "halfspace: offset must be finite");
  require(std::isfinite(band) && band > 0.0, "halfspace: band must be finite and > 0 (got " + std::to_string(band) + ")");
  require(box_lower.size() == normal.size(), "halfspace: the sampling box must have the normal's dimension");
  make_box(box_lower, box_upper);  // validates the box
  auto h = std::make_unique<HalfSpace>(normal, offset, band, box_lower, box_upper);
  require(h->near_side_meets_box(), "halfspace: its near side {0 <= margin <= band} does not meet the sampling box");
  return h;
}

void sample_unit_ball(Rng& rng, int n, double* u) {
  std::normal_distribution<double> normal(0.0, 1.0);
  double norm2 = 0.0;
  do {
    norm2 = 0.0;
    for (int i = 0; i < n; ++i) {
      u[i] = normal(rng);
      norm2 += u[i] * u[i];
    }
  } while (norm2 == 0.0);
  const double scale = std::pow(uniform01(rng), 1.0 / n) / std::sqrt(norm2);
  for (int i = 0; i < n; ++i) u[i] *= scale;
}

void ScalarFunction::grad(const double* x, double* g) const {
  if (gradient) {
    gradient(x, g);
    return;
  }
  const double h0 = std::cbrt(std::numeric_limits<double>::epsilon());
  Eigen::VectorXd xp = Eigen::Map<const Eigen::VectorXd>(x, dimension);
  for (int i = 0; i < dimension; ++i) {
    const double xi = xp[i], h = h0 * std::max(1.0, std::abs(xi));
    xp[i] = xi + h;
    const double fp = value(xp.data());
    xp[i] = xi - h;
    const double fm = value(xp.data());
    xp[i] = xi;
    g[i] = (fp - fm) / (2.0 * h);
  }
}

void SafeSetSampler::sample(const ScalarFunction& phi, const Set& region, Rng& rng, double* x) const {
  const int n = region.dimension();
  require(phi.dimension == n, "SafeSetSampler: phi and region have different dimensions");
  if (cover) {
    require(cover->dimension() == n, "SafeSetSampler: the cover and the region have different dimensions");
    cover->sample(rng, x);
    return;
  }
  const bool boundary = uniform01(rng) < boundary_fraction;
  const double target = -delta * uniform01(rng);
  const double ftol = tol * std::max(1.0, delta);
  Eigen::VectorXd g(n);
  Eigen::Map<Eigen::VectorXd> xv(x, n);
  for (int attempt = 0; attempt < max_attempts; ++attempt) {
    region.sample(rng, x);
    if (!boundary) {
      if (phi.value(x) <= 0.0) return;
      continue;
    }
    bool converged = false;
    for (int k = 0; k < newton_steps; ++k) {
      const double r = phi.value(x) - target;
      if (!std::isfinite(r)) break;
      if (std::abs(r) <= ftol) {
        converged = true;
        break;
      }
      phi.grad(x, g.data());
      const double g2 = g.squaredNorm();
      if (!(g2 > 0.0) || !std::isfinite(g2)) break;
      xv -= (r / g2) * g;
    }
    if (converged && phi.value(x) <= 0.0 && region.contains(x)) return;
  }
  throw NumericalError("safe-set sampler: no state with phi <= 0 found in the region after " +
                       std::to_string(max_attempts) + " attempts (is {phi <= 0} empty there?)");
}

double sample_bound_epsilon(std::size_t N, double beta) {
  require(N > 0, "sample bound: N must be > 0");
  require(beta > 0.0 && beta < 1.0, "sample bound: beta (1 - confidence) must be in (0, 1)");
  return std::log(1.0 / beta) / static_cast<double>(N);
}

double beta_from_confidence(double confidence, const std::string& field) {
  if (!(confidence < 1.0) || !(confidence > 0.0))
    throw InputError(field + ": " + format_number(confidence) +
                     " is not a confidence 1 - beta in (0.5, 1) (e.g. 0.99 or 0.999999)");
  if (!(confidence > kMinConfidence))
    throw InputError(field + ": " + format_number(confidence) + " is not a confidence above 0.5; \"confidence\" is "
                     "1 - beta (0.999 allows a 0.1 % chance that the bound is wrong). If " + format_number(confidence) +
                     " is the allowed chance beta, write confidence " + format_number(1.0 - confidence, 12) +
                     " or name it \"beta\"");
  return 1.0 - confidence;
}

double checked_beta(double beta, const std::string& field) {
  if (!(beta > 0.0 && beta < 1.0 - kMinConfidence))
    throw InputError(field + ": " + format_number(beta) + " is not a beta in (0, 0.5): beta = 1 - confidence is the "
                     "allowed chance that the sample bound is wrong (e.g. 1e-6)" +
                     (beta >= 0.5 && beta < 1.0 ? "; " + format_number(beta) + " looks like a confidence: write "
                                                  "\"confidence\": " + format_number(beta)
                                                : std::string()));
  return beta;
}

std::size_t samples_needed(double epsilon, double beta) {
  require(epsilon > 0.0 && epsilon < 1.0, "samples_needed: epsilon must be in (0, 1)");
  require(beta > 0.0 && beta < 1.0, "samples_needed: beta must be in (0, 1)");
  return static_cast<std::size_t>(std::ceil(std::log(1.0 / beta) / epsilon));
}

SampleStatistics make_statistics(std::size_t samples, std::size_t passed, std::uint64_t seed, double beta) {
  SampleStatistics s;
  s.samples = samples;
  s.passed = passed;
  s.seed = seed;
  s.beta = beta;
  s.epsilon = (samples > 0 && passed == samples) ? sample_bound_epsilon(samples, beta)
                                                 : std::numeric_limits<double>::quiet_NaN();
  return s;
}

std::string SampleStatistics::vacuous_reason(double max_epsilon) const {
  std::size_t needed = static_cast<std::size_t>(std::floor(std::log(1.0 / beta) / max_epsilon)) + 1;
  return "all " + std::to_string(passed) + " samples pass, but epsilon = ln(1/beta)/N = " + format_number(epsilon) +
         " >= " + format_number(max_epsilon) + " bounds nothing: at least " + std::to_string(needed) +
         " samples are needed at confidence " + format_number(1.0 - beta);
}

Json SampleStatistics::to_json() const {
  Json j{{"samples", samples}, {"passed", passed}, {"seed", seed}, {"beta", beta}, {"confidence", 1.0 - beta}};
  if (std::isfinite(epsilon)) {
    j["epsilon"] = epsilon;
    j["bound"] = "with confidence 1 - beta, the violation probability is below epsilon = ln(1/beta)/N";
  } else {
    j["epsilon"] = nullptr;
    j["bound"] = "no bound: not every sample passed";
  }
  return j;
}

Eigen::MatrixXd sample_set(const Set& set, std::size_t N, std::uint64_t seed) {
  Eigen::MatrixXd X(set.dimension(), static_cast<Eigen::Index>(N));
  for (std::size_t i = 0; i < N; ++i) {
    Rng rng = sample_stream(seed, i);
    set.sample(rng, X.col(static_cast<Eigen::Index>(i)).data());
  }
  return X;
}

}  // namespace mcv::verify
