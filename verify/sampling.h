#pragma once
// Sets of states, seeded sampling from them, and the statistics of sampled claims.
//
// A Set is a region of R^n described by a continuous signed margin m(x): m > 0 in the interior, m < 0 outside,
// m = 0 on the boundary (for boxes and balls it is the signed Euclidean distance to the boundary). Root finding on
// m detects the time a trajectory enters the set. Each set also has a bounded sampling region from which
// sample() draws uniformly: the set itself for boxes and balls; for the complement of a bounded set its near side,
// a band of width w around the set ({0 < -m_inner <= w}, i.e. the set grown by w minus the set); for a half-space
// its near side {0 <= m <= w} within a given box; for a union the union of the components' sampling regions
// (uniform by component choice proportional to volume and acceptance with probability 1 / (number of components
// whose region holds the point)).
//
// The sample bound (scenario / binomial argument): if N i.i.d. samples from a distribution all pass a test, then
// with confidence at least 1 - beta the probability that a fresh sample fails is below
// epsilon = ln(1/beta) / N (because (1 - epsilon)^N <= exp(-epsilon N) = beta).

#include <Eigen/Dense>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/io.h"
#include "core/rng.h"

namespace mcv::verify {

class Set {
 public:
  virtual ~Set() = default;
  virtual int dimension() const = 0;
  // Signed margin (see above); x has dimension() entries.
  virtual double margin(const double* x) const = 0;
  bool contains(const double* x) const { return margin(x) >= 0.0; }
  // Uniform sample of the sampling region into x.
  virtual void sample(Rng& rng, double* x) const = 0;
  // Lebesgue volume of the sampling region (used to weight unions).
  virtual double sampling_volume() const = 0;
  // Whether x lies in the sampling region.
  virtual bool in_sampling_region(const double* x) const = 0;
  // Axis-aligned box [lo, hi] containing the sampling region.
  virtual void bounding_box(Eigen::VectorXd& lo, Eigen::VectorXd& hi) const = 0;
  virtual std::unique_ptr<Set> clone() const = 0;
  virtual Json to_json() const = 0;
};

// {lower <= x <= upper}. Throws InputError when sizes differ, entries are not finite, or lower_i > upper_i.
// lower_i == upper_i is allowed (a degenerate box: that coordinate is fixed).
std::unique_ptr<Set> make_box(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper);
// {||x - center|| <= radius}, radius > 0 and finite.
std::unique_ptr<Set> make_ball(const Eigen::VectorXd& center, double radius);
// The complement of a bounded set; sampled in the band of width `band` > 0 around it.
std::unique_ptr<Set> make_complement(std::unique_ptr<Set> inner, double band);
// The union of one or more sets of the same dimension.
std::unique_ptr<Set> make_union(std::vector<std::unique_ptr<Set>> sets);

// u uniform in the unit ball of R^n: direction from n standard normals, radius U^(1/n).
void sample_unit_ball(Rng& rng, int n, double* u);

// [lower, upper]; lower > upper is the empty range.
struct Range {
  double lower, upper;
  bool empty() const { return lower > upper; }
};

// A scalar function of the state with an optional gradient (central differences when absent) and an optional
// sound enclosure over boxes. All must be re-entrant.
struct ScalarFunction {
  int dimension = 0;
  std::function<double(const double* x)> value;
  std::function<void(const double* x, double* grad)> gradient;  // may be empty
  // May be empty. range(lo, hi) contains value(x) for every x with lo <= x <= hi at which value(x) is not NaN
  // (empty when value is NaN on the whole box); infinite bounds allowed. Interval arithmetic provides it for
  // expressions (lang/interval.h); level_set_cover.h relies on it being sound.
  std::function<Range(const double* lo, const double* hi)> range;
  void grad(const double* x, double* g) const;                  // gradient or central differences
};

// The half-space {x : normal . x >= offset}, unbounded; margin (normal . x - offset) / |normal|. Its sampling
// region is its near side within a box: {0 <= margin <= band} ∩ [box_lower, box_upper], sampled exactly
// through a level-set cover (level_set_cover.h). Throws InputError when the normal is zero or not finite, band
// is not > 0, the box is invalid, or the near side misses the box.
std::unique_ptr<Set> make_halfspace(const Eigen::VectorXd& normal, double offset, double band,
                                    const Eigen::VectorXd& box_lower, const Eigen::VectorXd& box_upper);

class LevelSetCover;  // level_set_cover.h

// States of {phi <= 0} inside a bounded region, in one of two ways.
// With `cover` set (build it once for this phi and region, level_set_cover.h): i.i.d. uniform states of the
// cover's set, {phi <= 0} ∩ region or a band {-delta <= phi <= 0} ∩ region, exactly; the draws then ignore
// delta, boundary_fraction and the Newton settings. This is the distribution a sample bound over "the set" needs.
// Without: boundary-biased draws: with probability `boundary_fraction` a state with phi in [-delta, 0] (a
// uniform level t in [-delta, 0], a uniform point of the region projected onto {phi = t} by damped Newton steps
// along the gradient, accepted when |phi - t| <= tol and it stays in the region), otherwise a uniform state of
// region ∩ {phi <= 0} (plain rejection). The mixture is not uniform on either set, so a bound from it holds for
// that mixture only. Throws NumericalError when max_attempts draws give no accepted state (the set is empty or
// tiny within the region) and, with a cover, what LevelSetCover::sample throws.
struct SafeSetSampler {
  double delta = 0.05;
  double boundary_fraction = 0.5;
  int max_attempts = 10000;
  int newton_steps = 30;
  double tol = 1e-9;  // on |phi(x) - t|, relative to max(1, delta)
  std::shared_ptr<const LevelSetCover> cover = nullptr;  // immutable, shared by the options copies holding it
  void sample(const ScalarFunction& phi, const Set& region, Rng& rng, double* x) const;
};

// The largest sample count any input may ask for (task obligations, invariance specs, generalisation trials):
// 10^6 trajectories is days of CPU time, and larger counts only come from typos ("1e12").
inline constexpr std::size_t kMaxSampleCount = 1000000;

// "confidence" is 1 - beta everywhere (task files, invariance specs, reports). A confidence of at most
// kMinConfidence is a coin flip at best and almost always a beta written where 1 - beta belongs (0.01 meant as
// "1 % risk"): inputs reject it with a message saying so. Inputs may name beta itself ("beta": 1e-6) instead.
inline constexpr double kMinConfidence = 0.5;

// beta = 1 - confidence for a confidence read from `field` (e.g. `spec.json: field "confidence"`); throws
// InputError naming the field unless kMinConfidence < confidence < 1.
double beta_from_confidence(double confidence, const std::string& field);
// beta read as such from `field`; throws InputError naming the field unless 0 < beta < 1 - kMinConfidence.
double checked_beta(double beta, const std::string& field);

// A certified sampled claim must state epsilon < kMaxCertifiedEpsilon: a bound "violation probability below 1"
// or more says nothing (every probability is at most 1), so a claim whose N samples all pass with
// ln(1/beta)/N >= 1 (N <= ln(1/beta)) is inconclusive, never certified.
inline constexpr double kMaxCertifiedEpsilon = 1.0;

// epsilon = ln(1/beta) / N. Throws InputError when N == 0 or beta not in (0, 1).
double sample_bound_epsilon(std::size_t N, double beta);
// The smallest N with ln(1/beta) / N <= epsilon.
std::size_t samples_needed(double epsilon, double beta);

// The statistics carried by every sampled claim.
struct SampleStatistics {
  std::size_t samples = 0;   // N drawn
  std::size_t passed = 0;    // samples that passed
  std::uint64_t seed = 0;
  double beta = 1e-6;        // 1 - confidence
  double epsilon = NAN;      // ln(1/beta)/N when every sample passed, NaN otherwise
  Json to_json() const;      // {"samples","passed","seed","beta","confidence","epsilon","bound"}
  // Every sample passed and epsilon < max_epsilon (kMaxCertifiedEpsilon unless a caller screens only).
  bool bounds_something(double max_epsilon = kMaxCertifiedEpsilon) const { return epsilon < max_epsilon; }
  // "all 3 samples pass, but epsilon = ln(1/beta)/N = 1.54 >= 1 bounds nothing: at least 5 samples are needed
  // at confidence 0.99": the reason a passing claim is inconclusive.
  std::string vacuous_reason(double max_epsilon = kMaxCertifiedEpsilon) const;
};
SampleStatistics make_statistics(std::size_t samples, std::size_t passed, std::uint64_t seed, double beta);

// n x N matrix of states; column i drawn from sample_stream(seed, i) (independent of threads).
Eigen::MatrixXd sample_set(const Set& set, std::size_t N, std::uint64_t seed);

}  // namespace mcv::verify
