#include "verify/level_set_cover.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <queue>

#include "core/error.h"

namespace mcv::verify {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double uniform01(Rng& rng) { return std::uniform_real_distribution<double>(0.0, 1.0)(rng); }

// A box being refined: corners [lo, hi] (2n doubles), its volume and bisection depth.
struct Pending {
  std::vector<double> corners;
  double volume = 0.0;
  int depth = 0;
  bool operator<(const Pending& o) const { return volume < o.volume; }  // largest first in a priority_queue
};

enum class Verdict { kOutside, kInside, kUndecided };

// The refinement behind a cover (the algorithm in the header). Boxes are corners [lo (n), hi (n)].
class Bisection {
 public:
  Bisection(const ScalarFunction& phi, double lower, double upper, const std::vector<double>& widths,
            bool enclosure)
      : phi_(phi), lower_(lower), upper_(upper), widths_(widths), n_(widths.size()), enclosure_(enclosure) {}

  // Refines `root`, largest undecided box first, until nothing is undecided or the budget is spent.
  void run(std::vector<double> root, const LevelSetCoverOptions& o) {
    consider(std::move(root), 0);
    while (enclosure_ && !queue_.empty() && kept_.size() + queue_.size() < o.max_boxes &&
           evaluations_ + 2 <= o.max_evaluations) {
      Pending p = queue_.top();
      queue_.pop();
      split(std::move(p), o.max_depth);
    }
    exhausted_ = enclosure_ && (exhausted_ || !queue_.empty());
    for (; !queue_.empty(); queue_.pop()) kept_.push_back(queue_.top().corners);  // undecided at the end
  }

  // The volume over the region's non-degenerate dimensions.
  double volume(const std::vector<double>& c) const {
    double v = 1.0;
    for (std::size_t i = 0; i < n_; ++i)
      if (widths_[i] > 0.0) v *= c[n_ + i] - c[i];
    return v;
  }
  const std::vector<std::vector<double>>& kept() const { return kept_; }
  std::size_t inside() const { return inside_; }
  std::size_t evaluations() const { return evaluations_; }
  bool exhausted() const { return exhausted_; }

 private:
  Verdict classify(const std::vector<double>& c) {
    if (!enclosure_) return Verdict::kUndecided;
    ++evaluations_;
    const Range r = phi_.range(c.data(), c.data() + n_);
    if (r.empty() || r.lower > upper_ || r.upper < lower_) return Verdict::kOutside;
    return (r.lower >= lower_ && r.upper <= upper_) ? Verdict::kInside : Verdict::kUndecided;
  }

  void consider(std::vector<double> c, int depth) {
    const Verdict v = classify(c);
    if (v == Verdict::kInside) {
      kept_.push_back(std::move(c));
      ++inside_;
    } else if (v == Verdict::kUndecided) {
      const double vol = volume(c);
      queue_.push(Pending{std::move(c), vol, depth});
    }
  }

  // The dimension whose width, relative to the region's width there, is largest.
  std::size_t split_dimension(const std::vector<double>& c) const {
    std::size_t d = 0;
    double widest = -1.0;
    for (std::size_t i = 0; i < n_; ++i) {
      const double w = widths_[i] > 0.0 ? (c[n_ + i] - c[i]) / widths_[i] : 0.0;
      if (w > widest) {
        widest = w;
        d = i;
      }
    }
    return d;
  }

  void split(Pending p, int max_depth) {
    const std::size_t d = split_dimension(p.corners);
    const double lo = p.corners[d], hi = p.corners[n_ + d], mid = lo + 0.5 * (hi - lo);
    if (p.depth >= max_depth || !(mid > lo && mid < hi)) {  // no further refinement: kept undecided
      kept_.push_back(std::move(p.corners));
      exhausted_ = true;
      return;
    }
    std::vector<double> left = p.corners, right = std::move(p.corners);
    left[n_ + d] = mid;
    right[d] = mid;
    consider(std::move(left), p.depth + 1);
    consider(std::move(right), p.depth + 1);
  }

  const ScalarFunction& phi_;
  double lower_, upper_;
  const std::vector<double>& widths_;
  std::size_t n_;
  bool enclosure_;
  std::priority_queue<Pending> queue_;
  std::vector<std::vector<double>> kept_;
  std::size_t inside_ = 0, evaluations_ = 0;
  bool exhausted_ = false;
};

// The shortest text that reads back as v ("0", "-0.05").
std::string format_level(double v) {
  char buf[40];
  for (int digits = 15; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

}  // namespace

void LevelSetCoverOptions::validate(const std::string& where) const {
  require(max_boxes >= 1, where + ": max_boxes must be >= 1");
  require(max_depth >= 1, where + ": max_depth must be >= 1");
  require(max_evaluations >= 1, where + ": max_evaluations must be >= 1");
  require(max_attempts >= 1, where + ": max_attempts must be >= 1");
}

LevelSetCover::LevelSetCover(const ScalarFunction& phi, const Set& region, double lower, double upper,
                             const LevelSetCoverOptions& options)
    : n_(region.dimension()), phi_(phi), region_(region.clone()), lower_(lower), upper_(upper), options_(options) {
  options.validate("LevelSetCover");
  require(phi.dimension == n_ && static_cast<bool>(phi.value),
          "LevelSetCover: phi must have a value function and the region's dimension " + std::to_string(n_));
  require(!std::isnan(lower) && !std::isnan(upper) && lower <= upper,
          "LevelSetCover: levels must satisfy lower <= upper (got " + format_level(lower) + ", " +
              format_level(upper) + ")");
  enclosure_ = static_cast<bool>(phi.range);
  build(options);
}

void LevelSetCover::build(const LevelSetCoverOptions& options) {
  Eigen::VectorXd lo, hi;
  region_->bounding_box(lo, hi);
  require(lo.allFinite() && hi.allFinite(), "LevelSetCover: the region must be bounded");
  const std::size_t n = static_cast<std::size_t>(n_);
  std::vector<double> root(2 * n);
  widths_.assign(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    root[i] = lo[static_cast<Eigen::Index>(i)];
    root[n + i] = hi[static_cast<Eigen::Index>(i)];
    widths_[i] = root[n + i] - root[i];
  }
  Bisection b(phi_, lower_, upper_, widths_, enclosure_);
  region_volume_ = b.volume(root);
  b.run(std::move(root), options);
  inside_ = b.inside();
  evaluations_ = b.evaluations();
  exhausted_ = b.exhausted();
  double total = 0.0;
  for (const std::vector<double>& c : b.kept()) {
    bounds_.insert(bounds_.end(), c.begin(), c.end());
    total += b.volume(c);
    cumulative_.push_back(total);
  }
}

std::string LevelSetCover::method() const {
  return enclosure_ ? "interval cover (bisection on sound enclosures of phi), then rejection within the cover"
                    : "plain rejection from the region's bounding box (phi has no interval enclosure)";
}

std::string LevelSetCover::set_description() const {
  if (lower_ == -kInf && upper_ == kInf) return "the region";
  if (lower_ == -kInf) return "phi <= " + format_level(upper_);
  if (upper_ == kInf) return "phi >= " + format_level(lower_);
  return format_level(lower_) + " <= phi <= " + format_level(upper_);
}

bool LevelSetCover::accepts(const double* x) const {
  if (!region_->in_sampling_region(x)) return false;
  const double v = phi_.value(x);
  return v >= lower_ && v <= upper_;  // false for NaN
}

void LevelSetCover::draw(Rng& rng, double* x) const {
  const std::size_t n = static_cast<std::size_t>(n_);
  const double pick = uniform01(rng) * cumulative_.back();
  const std::size_t k = std::min<std::size_t>(
      static_cast<std::size_t>(std::upper_bound(cumulative_.begin(), cumulative_.end(), pick) - cumulative_.begin()),
      cumulative_.size() - 1);
  const double* c = bounds_.data() + 2 * n * k;
  for (std::size_t i = 0; i < n; ++i) x[i] = std::clamp(c[i] + (c[n + i] - c[i]) * uniform01(rng), c[i], c[n + i]);
}

std::size_t LevelSetCover::sample(Rng& rng, double* x) const {
  if (provably_empty())
    throw InputError("level-set cover: {" + set_description() + "} is provably empty in the region (interval "
                     "bounds exclude every box); there is nothing to sample");
  for (std::size_t attempt = 1; attempt <= options_.max_attempts; ++attempt) {
    draw(rng, x);
    if (!accepts(x)) continue;
    draws_ += attempt;
    accepted_ += 1;
    return attempt;
  }
  draws_ += options_.max_attempts;
  throw NumericalError("level-set cover: no state with " + set_description() + " in " +
                       std::to_string(options_.max_attempts) + " draws from a cover of " + std::to_string(boxes()) +
                       " boxes (" + std::to_string(undecided_boxes()) + " undecided); raise max_boxes");
}

double LevelSetCover::acceptance_rate() const {
  const std::uint64_t d = draws();
  return d == 0 ? std::numeric_limits<double>::quiet_NaN() : static_cast<double>(accepted()) / static_cast<double>(d);
}

double LevelSetCover::estimate_set_volume(std::size_t draws, std::uint64_t seed) const {
  if (provably_empty() || draws == 0) return 0.0;
  Rng rng(seed);
  std::vector<double> x(static_cast<std::size_t>(n_));
  std::size_t hits = 0;
  for (std::size_t k = 0; k < draws; ++k) {
    draw(rng, x.data());
    hits += accepts(x.data()) ? 1 : 0;
  }
  return cover_volume() * static_cast<double>(hits) / static_cast<double>(draws);
}

Json LevelSetCover::to_json() const {
  const double rate = acceptance_rate();
  auto number = [](double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); };
  return Json{{"set", "{x in region : " + set_description() + "}"},
              {"region", region_->to_json()},
              {"method", method()},
              {"boxes", boxes()},
              {"inside_boxes", inside_boxes()},
              {"undecided_boxes", undecided_boxes()},
              {"cover_volume", cover_volume()},
              {"region_box_volume", region_volume_},
              {"cover_fraction", number(region_volume_ > 0.0 ? cover_volume() / region_volume_ : NAN)},
              {"budget_exhausted", exhausted_},
              {"evaluations", evaluations_},
              {"provably_empty", provably_empty()},
              {"draws", draws()},
              {"accepted", accepted()},
              {"acceptance_rate", number(rate)},
              {"set_volume_estimate", number(rate * cover_volume())},
              {"options", Json{{"max_boxes", options_.max_boxes},
                               {"max_depth", options_.max_depth},
                               {"max_evaluations", options_.max_evaluations},
                               {"max_attempts", options_.max_attempts}}}};
}

}  // namespace mcv::verify
