#pragma once
// `mcverify invariance`: certify a safety property of a closed loop written as expressions.
//
// Spec (JSON):
//   {"states": ["x1", ...], "inputs": ["u0", ...],                       inputs optional (default [])
//    "dynamics": {"x1": "-2.5*x1 + x2*x3 + u0", ...},                    one expression per state, over states+inputs
//    "discrete": false,                                                   true: dynamics give next-state expressions
//    "period": 0.01,                                                      optional: sampled-data controller (ZOH) for
//                                                                         continuous dynamics; step time when discrete
//    "controller": {"u0": "-4*x1 - x2*x3", ...},                          one expression per input, over states
//    "safety_index": "x1**2 + x2**2 - 0.25",                              phi(states); safe set {phi <= 0}
//    "initial_set": {"type": "box", "lower": [...], "upper": [...]} | {"type": "ball", "center": [...], "radius": r},
//    "unsafe_set": the same, with "complement": true (and optional "band" > 0: width of the sampled near side),
//                  or {"type": "halfspace", "normal": [...], "offset": b, "band": w}: {x : normal . x >= offset},
//                  unbounded, sampled on its near side {0 <= distance to the boundary <= w} within the region
//                  (default w: kDefaultHalfspaceBand times the region's longest edge),
//                  or {"type": "union", "sets": [...]} of any of these,
//    "horizon": 10.0, "samples": 2000, "confidence": 0.999999, "seed": 1,
//    optional: "region": a box or ball bounding the sampled states of {phi <= 0} (default below),
//              "delta": 0.05 (the boundary band {-delta <= phi <= 0}),
//              "boundary_fraction": 0.5 (the band claim draws ceil(boundary_fraction * samples) states; 0: none),
//              "tolerance": 0 (a violation is phi > tolerance),
//              "cover": {"max_boxes": 20000, "max_depth": 60} (the level-set cover, level_set_cover.h),
//              "integrator": {"method": "adams"|"bdf_dense"|"bdf_klu", "rtol": 1e-6, "atol": 1e-9, "max_steps": N}}
// "confidence" is 1 - beta, as in task files and reports (0.999999: the sample bound is wrong with probability at
// most beta = 1e-6), in (0.5, 1) (verify::beta_from_confidence: a value at or below 0.5 is almost certainly a beta
// and is refused); or give "beta" itself in (0, 0.5), never both. "samples" is an integer from 1 to
// kMaxSampleCount (10^6). A condition whose samples all pass but whose epsilon = ln(1/beta)/N is at least
// kMaxCertifiedEpsilon (1) is inconclusive: its bound says nothing.
// Expressions use lang/expression.h (Python syntax: **, sin, cos, exp, sqrt, abs, min, max, clip, ...).
//
// Default region (no "region"; the rule used is stated in the report's "region"):
//   - unsafe set without half-spaces (bounded sampled region): the bounding box of the initial set and of the
//     unsafe set's sampled region (its near-side band for a complement);
//   - unsafe set with half-spaces: the initial set's bounding box grown kDefaultRegionGrowth (4) times about its
//     centre c (a zero half-width takes the widest grown one, or 1 when the initial set is a point), joined with
//     that grown box moved to centre on each half-space boundary's point nearest c, and with the sampled boxes
//     of the union's bounded members. So the region reaches from the initial set to every boundary.
//
// Conditions, each a sampled claim over a stated set (its "sampled_set" in the report):
//   1. phi <= 0 at i.i.d. uniform states of the initial set;
//   2. phi > 0 at i.i.d. states of the unsafe set's sampled region (uniform; its near side for a complement or a
//      half-space);
//   3. invariance: no trajectory from i.i.d. uniform states of S = {x in region : phi(x) <= 0} reaches
//      phi > tolerance within the horizon. The states are drawn exactly uniformly on S through a provable
//      interval cover of S (level_set_cover.h), so its bound holds over S itself, however small S is within the
//      region; an empty cover proves S empty (reported as such: the claim is vacuous). Separately, as its own
//      sampled claim with its own N and epsilon ("boundary_band" in the evidence), trajectories from i.i.d.
//      uniform states of the band {x in region : -delta <= phi(x) <= 0}, where violations start;
//   4. no trajectory from i.i.d. uniform states of the initial set enters the unsafe set within the horizon.
// Certified: every condition holds on its samples. Refuted: a sample broke one of them (the counterexample says
// which). Inconclusive: the engine could not decide (integration failure, step budget, sampler budget, too few
// samples for the confidence). An integration failure from non-finite dynamics names the expression, the
// operation and the state (ClosedLoop::explain_nonfinite), e.g. `dynamics "v" at [p = -0.01, v = 1]:
// sqrt(p) = nan: square root of a negative number (p = -0.01)`; a state that grew by more than 1e8 is reported
// as a possible finite escape time.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/io.h"
#include "lang/expression.h"
#include "verify/closed_loop.h"
#include "verify/ensemble.h"
#include "verify/level_set_cover.h"
#include "verify/obligations.h"
#include "verify/sampling.h"

namespace mcv::verify {

// The default-region rule above: growth of the initial set's box, and the default near-side band of a
// half-space as a fraction of the region's longest edge.
inline constexpr double kDefaultRegionGrowth = 4.0;
// Documented bounds of a spec: horizon / period (sampled-data and discrete loops) and cover.max_boxes.
inline constexpr double kMaxHorizonPeriods = 1e7;
inline constexpr std::size_t kMaxCoverBoxes = 10000000;
inline constexpr double kDefaultHalfspaceBand = 0.25;
// The region rules, as the report states them.
extern const char* const kRegionGiven;
extern const char* const kRegionDefaultBounded;
extern const char* const kRegionDefaultHalfspace;

// A scalar function of the state from an expression over the states (in order), with its symbolic gradient
// (lang::Expression::derivative) and its interval enclosure over boxes (lang/interval.h); thread-safe like the
// expression itself.
ScalarFunction scalar_function(const lang::Expression& e);

struct InvarianceSpec {
  std::vector<std::string> states, inputs;
  lang::ExpressionSet dynamics;    // over states + inputs, in the order of `states`
  lang::ExpressionSet controller;  // over states, in the order of `inputs`
  lang::Expression safety_index;   // over states
  bool discrete = false;
  double period = 0.0;             // > 0: sampled-data (continuous) or step time (discrete, default 1)
  std::unique_ptr<Set> initial_set, unsafe_set, region;
  std::string region_rule;         // how the region was chosen (kRegion*)
  double horizon = 10.0;
  std::size_t samples = 1000;
  double beta = 1e-6;
  std::uint64_t seed = 1;
  double delta = 0.05;
  double boundary_fraction = 0.5;
  double tolerance = 0.0;
  LevelSetCoverOptions cover;
  IntegratorOptions integrator;

  // The closed loop described by the spec (continuous, sampled-data or discrete), with the analytic Jacobian
  // from symbolic derivatives.
  std::unique_ptr<ClosedLoop> closed_loop() const;
  // phi with its symbolic gradient.
  ScalarFunction phi() const;
};

// Parses a spec; `where` names the file in messages: `spec.json: field "initial_set.lower": entry 1 is null,
// expected a finite number`. Rejects unknown fields, unknown variables, wrong arity, non-finite or non-numeric
// bounds, empty sets (lower > upper, radius <= 0), missing fields and wrong dimensions, by throwing InputError.
InvarianceSpec parse_invariance_spec(const Json& spec, const std::string& where);
InvarianceSpec load_invariance_spec(const std::string& path);  // read_json_file + parse (where = path)

struct InvarianceReport {
  ObligationStatus status = ObligationStatus::kInconclusive;
  std::vector<Obligation> conditions;  // the four conditions, in the order above
  std::optional<Counterexample> counterexample;
  std::string counterexample_condition;
  Json region = Json::object();        // {"set": the region, "rule": how it was chosen}
  double seconds = 0.0;
  int threads = 1;
  // {"status", "counterexample" (with "condition") or null, "conditions": [...] (each with "sampled_set", and
  //  for the invariance condition "acceptance_rate", "cover_boxes", "cover_fraction" and "boundary_band"),
  //  "region", "sample_bound", "timings"}. Everything outside "timings" is independent of the thread count and
  //  the machine.
  Json to_json() const;
};

// Names of the four conditions.
extern const char* const kConditionInitial;    // "phi <= 0 on the initial set"
extern const char* const kConditionUnsafe;     // "phi > 0 on the unsafe set"
extern const char* const kConditionInvariance; // "invariance of {phi <= 0} along trajectories"
extern const char* const kConditionReach;      // "reaching the unsafe set"

InvarianceReport run_invariance(const InvarianceSpec& spec, int threads = 1);

}  // namespace mcv::verify
