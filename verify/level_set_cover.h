#pragma once
// A provable cover of a level set S = {x in region : lower <= phi(x) <= upper} by disjoint boxes, and exact
// uniform i.i.d. sampling of S through it, for sets far smaller than their region (a safe set that is 1e-6 of the
// sampling box, a thin band {-delta <= phi <= 0}) where plain rejection from the region gives up.
//
// Cover. The region's bounding box is bisected, largest box first, at the midpoint of the dimension whose width
// divided by the region's width there is largest. On each box a sound enclosure [a, b] of phi
// (ScalarFunction::range; interval arithmetic for expressions, lang/interval.h) decides:
//   [a, b] misses [lower, upper] (or is empty: phi is NaN on the whole box) -> the box holds no point of S: dropped;
//   [a, b] inside [lower, upper]                                            -> every point is in S: kept whole;
//   otherwise                                                               -> split again, while the budget lasts.
// When the budget (max_boxes kept, max_depth bisections on a path, max_evaluations enclosures) is spent, the
// undecided boxes left are kept. The kept boxes are disjoint (up to shared faces, of measure zero) and their
// union contains S: a box is only ever dropped on a proof that it misses S.
//
// Sampling. A kept box with probability proportional to its volume, a uniform point of it, accepted when
// lower <= phi(x) <= upper (NaN is never accepted) and x lies in the region's sampling region: rejection sampling
// from the uniform distribution on the cover, so every accepted point is uniform on S and points drawn from
// independent streams are i.i.d. uniform on S. The acceptance rate is vol(S) / vol(cover), against
// vol(S) / vol(region box) for plain rejection from the region.
//
// An empty cover proves S empty (within the region): a property of the problem, reported by provably_empty(),
// not a numerical failure. When phi has no enclosure (a C++ ScalarFunction without `range`), the cover is the
// region's bounding box itself, i.e. plain rejection, and method() says so.
//
// Volumes are taken over the dimensions in which the region's bounding box has positive width (a coordinate the
// region fixes is fixed in every box too). The cover is immutable after construction apart from its draw counters
// (atomic), so sample() may run on several threads at once.

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/io.h"
#include "core/rng.h"
#include "verify/sampling.h"

namespace mcv::verify {

struct LevelSetCoverOptions {
  std::size_t max_boxes = 20000;           // kept boxes at most (each 2n doubles)
  int max_depth = 60;                      // bisections along one path (about 60/n halvings per dimension)
  std::size_t max_evaluations = 1000000;   // enclosures of phi computed while building, at most
  std::size_t max_attempts = 1000000;      // draws for one sample before sample() gives up
  // Throws InputError naming `where` and the field unless every entry is >= 1.
  void validate(const std::string& where) const;
};

class LevelSetCover {
 public:
  // Covers {x in region : lower <= phi(x) <= upper}; lower may be -inf, upper +inf, lower <= upper. Copies phi
  // and clones the region. Throws InputError on a dimension mismatch, an empty phi.value, NaN or crossed levels,
  // an unbounded region or invalid options.
  LevelSetCover(const ScalarFunction& phi, const Set& region, double lower, double upper,
                const LevelSetCoverOptions& options = {});
  LevelSetCover(const LevelSetCover&) = delete;
  LevelSetCover& operator=(const LevelSetCover&) = delete;

  int dimension() const { return n_; }
  bool provably_empty() const { return boxes() == 0; }
  std::size_t boxes() const { return cumulative_.size(); }
  std::size_t inside_boxes() const { return inside_; }          // kept whole: every point is in S
  std::size_t undecided_boxes() const { return boxes() - inside_; }
  double cover_volume() const { return cumulative_.empty() ? 0.0 : cumulative_.back(); }
  double region_box_volume() const { return region_volume_; }
  bool budget_exhausted() const { return exhausted_; }           // some box was still undecided at the end
  bool has_enclosure() const { return enclosure_; }              // false: plain rejection from the region
  std::string method() const;
  std::string set_description() const;                           // "phi <= 0", "-0.05 <= phi <= 0", ...

  // Draws a uniform point of S into x (dimension() doubles) and returns the number of draws it took. Throws
  // InputError when S is provably empty (check provably_empty() first) and NumericalError after
  // options.max_attempts draws without acceptance.
  std::size_t sample(Rng& rng, double* x) const;
  // Whether x is in S.
  bool accepts(const double* x) const;

  // Draws and acceptances made by sample() so far (every thread, every call since construction).
  std::uint64_t draws() const { return draws_.load(); }
  std::uint64_t accepted() const { return accepted_.load(); }
  // accepted / draws, NaN before the first draw.
  double acceptance_rate() const;
  // vol(S) estimated from `draws` uniform points of the cover under `seed` (the counters are not touched).
  double estimate_set_volume(std::size_t draws, std::uint64_t seed) const;

  // {"set", "region", "method", "boxes", "inside_boxes", "undecided_boxes", "cover_volume", "region_box_volume",
  //  "cover_fraction", "budget_exhausted", "evaluations", "provably_empty", "draws", "accepted",
  //  "acceptance_rate", "set_volume_estimate" (acceptance_rate * cover_volume), "options"}.
  Json to_json() const;

 private:
  void build(const LevelSetCoverOptions& options);
  void draw(Rng& rng, double* x) const;  // uniform on the cover

  int n_ = 0;
  ScalarFunction phi_;
  std::unique_ptr<Set> region_;
  double lower_, upper_;
  LevelSetCoverOptions options_;
  std::vector<double> widths_;      // the region box's widths (0: a fixed coordinate)
  std::vector<double> bounds_;      // box k: lower corner at [2nk, 2nk + n), upper corner at [2nk + n, 2nk + 2n)
  std::vector<double> cumulative_;  // cumulative volumes of the kept boxes
  std::size_t inside_ = 0, evaluations_ = 0;
  double region_volume_ = 0.0;
  bool exhausted_ = false, enclosure_ = false;
  mutable std::atomic<std::uint64_t> draws_{0}, accepted_{0};
};

}  // namespace mcv::verify
