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
//                  or {"type": "union", "sets": [...]},
//    "horizon": 10.0, "samples": 2000, "confidence": 1e-6, "seed": 1,
//    optional: "region": box for sampling {phi <= 0} (default: bounding box of the initial set and the unsafe
//              set's sampled region), "delta": 0.05 (boundary band phi in [-delta, 0]), "boundary_fraction": 0.5,
//              "tolerance": 0 (a violation is phi > tolerance),
//              "integrator": {"method": "adams"|"bdf_dense"|"bdf_klu", "rtol": 1e-6, "atol": 1e-9, "max_steps": N}}
// "confidence" is beta: the allowed probability that the sample bound is wrong (1e-6: 99.9999 % confidence).
// Expressions use lang/expression.h (Python syntax: **, sin, cos, exp, sqrt, abs, min, max, clip, ...).
//
// Certified: phi <= 0 on the sampled initial set, phi > 0 on the sampled unsafe set (its near side for a
// complement), no sampled trajectory from {phi <= 0} (boundary-biased) reaches phi > tolerance and none from
// the initial set enters the unsafe set within the horizon. Refuted: a sample broke one of these (the
// counterexample says which). Inconclusive: the engine could not decide (integration failure, step budget).

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/io.h"
#include "lang/expression.h"
#include "verify/closed_loop.h"
#include "verify/ensemble.h"
#include "verify/obligations.h"
#include "verify/sampling.h"

namespace mcv::verify {

// A scalar function of the state from an expression over the states (in order), with its symbolic gradient
// (lang::Expression::derivative); thread-safe like the expression itself.
ScalarFunction scalar_function(const lang::Expression& e);

struct InvarianceSpec {
  std::vector<std::string> states, inputs;
  lang::ExpressionSet dynamics;    // over states + inputs, in the order of `states`
  lang::ExpressionSet controller;  // over states, in the order of `inputs`
  lang::Expression safety_index;   // over states
  bool discrete = false;
  double period = 0.0;             // > 0: sampled-data (continuous) or step time (discrete, default 1)
  std::unique_ptr<Set> initial_set, unsafe_set, region;
  double horizon = 10.0;
  std::size_t samples = 1000;
  double beta = 1e-6;
  std::uint64_t seed = 1;
  double delta = 0.05;
  double boundary_fraction = 0.5;
  double tolerance = 0.0;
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
  double seconds = 0.0;
  int threads = 1;
  // {"status", "counterexample" (with "condition") or null, "conditions": [...], "sample_bound", "spec",
  //  "timings"}. Everything outside "timings" is independent of the thread count and the machine.
  Json to_json() const;
};

// Names of the four conditions.
extern const char* const kConditionInitial;    // "phi <= 0 on the initial set"
extern const char* const kConditionUnsafe;     // "phi > 0 on the unsafe set"
extern const char* const kConditionInvariance; // "invariance of {phi <= 0} along trajectories"
extern const char* const kConditionReach;      // "reaching the unsafe set"

InvarianceReport run_invariance(const InvarianceSpec& spec, int threads = 1);

}  // namespace mcv::verify
