#include "verify/invariance_spec.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "core/io.h"
#include "verify/ensemble.h"

namespace mcv::verify {
namespace {

const std::string kData = "tests/verify/data/";

Json load(const std::string& name) { return read_json_file(kData + name); }

// Expects parse_invariance_spec(j) to throw InputError whose message contains every fragment.
void expect_rejected(const Json& j, std::initializer_list<const char*> fragments) {
  try {
    parse_invariance_spec(j, "spec.json");
    ADD_FAILURE() << "accepted: " << j.dump();
  } catch (const InputError& e) {
    for (const char* f : fragments) EXPECT_NE(std::string(e.what()).find(f), std::string::npos) << e.what();
  }
}

TEST(InvarianceSpec, ParsesTheExampleAndBuildsTheLoop) {
  const InvarianceSpec s = parse_invariance_spec(load("di_filter.spec.json"), "di_filter.spec.json");
  EXPECT_EQ(s.states, (std::vector<std::string>{"p", "v"}));
  EXPECT_EQ(s.samples, 300u);
  EXPECT_DOUBLE_EQ(s.beta, 1e-3);
  auto loop = s.closed_loop();
  EXPECT_EQ(loop->time_model(), TimeModel::kContinuous);
  const double x[2] = {0.5, 0.2};
  double xd[2];
  loop->rhs(0.0, x, nullptr, xd);
  EXPECT_DOUBLE_EQ(xd[0], 0.2);
  EXPECT_DOUBLE_EQ(xd[1], std::min(1.0, 2 * (-0.1 - 2 * (0.5 - 0.8 + 0.1) - 0.2)));
  // Symbolic Jacobian of F = (v, u(p, v)) against central differences (a different computation).
  ASSERT_TRUE(loop->has_jacobian());
  Eigen::Matrix2d J;
  loop->jacobian(0.0, x, nullptr, J.data());
  EXPECT_DOUBLE_EQ(J(0, 1), 1.0);
  EXPECT_NEAR(J(1, 0), -4.0, 1e-12);  // u = 2(-0.1 - 2 phi - v) is active here: du/dp = -4
  EXPECT_NEAR(J(1, 1), -4.0, 1e-12);  // du/dv = 2(-1 - 1)
  const ScalarFunction phi = s.phi();
  double g[2];
  phi.grad(x, g);
  EXPECT_DOUBLE_EQ(g[0], 1.0);
  EXPECT_DOUBLE_EQ(g[1], 0.5);
}

TEST(InvarianceSpec, RejectsMalformedSpecsNamingTheField) {
  const Json base = load("di_filter.spec.json");
  Json j = base;
  j["dynamics"]["p"] = "v + w";
  expect_rejected(j, {"spec.json: field \"dynamics.p\"", "unknown variable \"w\""});
  j = base;
  j["controller"]["u"] = "sin(p, v)";
  expect_rejected(j, {"field \"controller.u\"", "sin expects 1 argument"});
  j = base;
  j["initial_set"]["lower"][1] = nullptr;
  expect_rejected(j, {"field \"initial_set.lower\"", "entry 1 is null", "finite number"});
  j = base;
  j["initial_set"]["upper"][0] = "nan";
  expect_rejected(j, {"field \"initial_set.upper\"", "entry 0 is a string (\"nan\")"});
  j = base;
  j["initial_set"]["lower"][0] = 1.0;  // > upper[0] = 0
  expect_rejected(j, {"field \"initial_set\"", "empty box", "lower[0]"});
  j = base;
  j["unsafe_set"] = Json{{"type", "ball"}, {"center", {1, 0}}, {"radius", 0.0}};
  expect_rejected(j, {"field \"unsafe_set.radius\"", "empty ball"});
  j = base;
  j.erase("horizon");
  expect_rejected(j, {"field \"horizon\": missing"});
  j = base;
  j["initial_set"]["lower"] = {0.0};
  expect_rejected(j, {"field \"initial_set.lower\"", "has 1 entries, expected 2"});
  j = base;
  j["dynamics"].erase("v");
  expect_rejected(j, {"field \"dynamics.v\": missing"});
  j = base;
  j["dynamics"]["q"] = "p";
  expect_rejected(j, {"field \"dynamics.q\"", "is not a state"});
  j = base;
  j["horizn"] = 3;
  expect_rejected(j, {"field \"horizn\": unknown field; did you mean \"horizon\"? (known: states, inputs,"});
  j = base;
  j["dynamics"]["V"] = "p";
  expect_rejected(j, {"field \"dynamics.V\": \"V\" is not a state; did you mean \"v\"? (p, v)"});
  j = base;
  j["initial_set"]["type"] = "bxo";
  expect_rejected(j, {"field \"initial_set.type\": unknown set type \"bxo\"; did you mean \"box\"?"});
  j = base;
  j["integrator"]["method"] = "adam";
  expect_rejected(j, {"field \"integrator.method\"", "unknown integrator method \"adam\"; did you mean \"adams\"?"});
  j = base;
  j["samples"] = 2.5;
  expect_rejected(j, {"field \"samples\": 2.5, expected an integer from 1 to 1000000"});
  j = base;
  j["initial_set"]["complement"] = true;
  expect_rejected(j, {"field \"initial_set.complement\"", "bounded"});
  j = base;
  j["unsafe_set"] = Json{{"type", "union"}, {"sets", Json::array()}};
  expect_rejected(j, {"field \"unsafe_set.sets\"", "non-empty"});
  j = base;
  j["states"] = {"p", "p"};
  expect_rejected(j, {"field \"states\"", "appears twice"});
  j = base;
  j["integrator"]["method"] = "rk4";
  expect_rejected(j, {"field \"integrator.method\"", "unknown integrator method"});
  // JSON has no NaN: the parser rejects the literal with line and column.
  EXPECT_THROW(Json::parse(R"({"horizon": NaN})"), Json::parse_error);
}

// "confidence" is 1 - beta, as in task files and reports; "beta" may be given instead; a confidence at or below
// 0.5 is almost certainly a beta and is refused with that said.
TEST(InvarianceSpec, ConfidenceIsOneMinusBeta) {
  Json j = load("di_filter.spec.json");
  j.erase("beta");
  j["confidence"] = 0.99;
  EXPECT_NEAR(parse_invariance_spec(j, "spec.json").beta, 0.01, 1e-15);
  j["confidence"] = 1e-3;
  expect_rejected(j, {"spec.json: field \"confidence\": 0.001 is not a confidence above 0.5; \"confidence\" is 1 - beta",
                      "If 0.001 is the allowed chance beta, write confidence 0.999"});
  j["confidence"] = 1.5;
  expect_rejected(j, {"field \"confidence\": 1.5 is not a confidence 1 - beta in (0.5, 1)"});
  j["beta"] = 1e-3;
  expect_rejected(j, {"field \"confidence\": give either \"confidence\" (1 - beta) or \"beta\", not both"});
  j.erase("confidence");
  j["beta"] = 0.99;
  expect_rejected(j, {"field \"beta\": 0.99 is not a beta in (0, 0.5)", "looks like a confidence"});
  j.erase("beta");
  expect_rejected(j, {"field \"confidence\": missing"});
  j["confidnce"] = 0.99;
  expect_rejected(j, {"field \"confidnce\": unknown field; did you mean \"confidence\"?"});
}

// Sample counts have the documented maximum (kMaxSampleCount); integral floats such as 1e3 are counts.
TEST(InvarianceSpec, SampleCountsAreBounded) {
  Json j = load("di_filter.spec.json");
  j["samples"] = 1000000000000LL;
  expect_rejected(j, {"field \"samples\": 1000000000000, expected an integer from 1 to 1000000"});
  j["samples"] = 1e12;
  expect_rejected(j, {"field \"samples\"", "expected an integer from 1 to 1000000"});
  j["samples"] = 0;
  expect_rejected(j, {"field \"samples\": 0, expected an integer from 1"});
  j["samples"] = "300";
  expect_rejected(j, {"field \"samples\": a string (\"300\")"});
  j["samples"] = 1e3;
  EXPECT_EQ(parse_invariance_spec(j, "spec.json").samples, 1000u);
}

// With N <= ln(1/beta) passing samples the bound epsilon = ln(1/beta)/N is >= 1 and says nothing: every
// sampled condition is inconclusive, never certified.
TEST(InvarianceSpec, VacuousBoundIsInconclusive) {
  Json j = load("di_filter.spec.json");
  j["samples"] = 6;  // ln(1000) = 6.9
  const InvarianceReport r = run_invariance(parse_invariance_spec(j, "spec.json"), 1);
  EXPECT_EQ(r.status, ObligationStatus::kInconclusive);
  for (const Obligation& c : r.conditions) {
    EXPECT_EQ(c.status, ObligationStatus::kInconclusive) << c.name;
    EXPECT_NE(c.message.find("epsilon = ln(1/beta)/N = 1.15129 >= 1 bounds nothing: at least 7 samples"),
              std::string::npos) << c.message;
  }
  j["samples"] = 7;  // epsilon 0.99 < 1 for the main claims, but the band claim draws ceil(0.5 * 7) = 4
  const InvarianceReport r7 = run_invariance(parse_invariance_spec(j, "spec.json"), 1);
  EXPECT_EQ(r7.conditions[0].status, ObligationStatus::kCertified) << r7.conditions[0].message;
  EXPECT_EQ(r7.conditions[2].status, ObligationStatus::kInconclusive);
  EXPECT_NE(r7.conditions[2].message.find("boundary band: all 4 samples pass, but epsilon"), std::string::npos)
      << r7.conditions[2].message;
}

// A trajectory whose dynamics stop being finite names the expression, the operation and the state.
TEST(InvarianceSpec, NonFiniteDynamicsNameTheExpressionAndTheState) {
  Json j = Json::parse(R"({"states": ["x", "y"], "dynamics": {"x": "-1", "y": "sqrt(x) - y"},
      "safety_index": "x - 10", "initial_set": {"type": "box", "lower": [0.5, 0], "upper": [1, 0]},
      "unsafe_set": {"type": "box", "lower": [11, -1], "upper": [12, 1]}, "horizon": 3, "samples": 20,
      "beta": 0.01, "seed": 1})");
  const InvarianceSpec s = parse_invariance_spec(j, "spec.json");
  const std::unique_ptr<ClosedLoop> loop = s.closed_loop();
  TrajectoryIntegrator integrator(*loop, {}, IntegratorOptions{});
  const TrajectoryResult r = integrator.run(Eigen::Vector2d(0.5, 0.0), 0.0, 3.0);
  ASSERT_EQ(r.status, TrajectoryStatus::kFailed);
  EXPECT_NE(r.message.find("dynamics \"y\" at [x = -"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("sqrt(x) = nan: square root of a negative number (x = -"), std::string::npos) << r.message;
  EXPECT_NEAR(r.t_end, 0.5, 1e-3);  // x = 0.5 - t reaches 0 at t = 0.5

  // Through the spec's conditions: the reach condition (from the initial set) is inconclusive with that text.
  const InvarianceReport rep = run_invariance(s, 1);
  EXPECT_EQ(rep.conditions[3].status, ObligationStatus::kInconclusive);
  EXPECT_NE(rep.conditions[3].message.find("square root of a negative number"), std::string::npos)
      << rep.conditions[3].message;

  auto failure = [&](const char* y_dot) {
    j["dynamics"]["y"] = y_dot;
    const std::unique_ptr<ClosedLoop> l = parse_invariance_spec(j, "spec.json").closed_loop();
    TrajectoryIntegrator in(*l, {}, IntegratorOptions{});
    const TrajectoryResult f = in.run(Eigen::Vector2d(0.5, 0.0), 0.0, 3.0);
    EXPECT_EQ(f.status, TrajectoryStatus::kFailed) << y_dot;
    return f.message;
  };
  const std::string d = failure("1 / x");
  EXPECT_NE(d.find("dynamics \"y\" at [x = "), std::string::npos) << d;
  EXPECT_NE(d.find("1 / x = "), std::string::npos) << d;
  const std::string l = failure("log(x)");
  EXPECT_NE(l.find(": log(x) = "), std::string::npos) << l;  // log of 0 at x = 0, or of a negative x past it
  EXPECT_NE(l.find("log of "), std::string::npos) << l;
}

// x' = x^2 from x0 = 1 escapes at t = 1: the failure says the state grew without bound.
TEST(InvarianceSpec, FiniteEscapeTimeIsNamed) {
  const Json j = Json::parse(R"({"states": ["x"], "dynamics": {"x": "x**2"}, "safety_index": "x - 1e300",
      "initial_set": {"type": "box", "lower": [1], "upper": [1]},
      "unsafe_set": {"type": "box", "lower": [2e300], "upper": [3e300]}, "horizon": 2, "samples": 20,
      "beta": 0.01, "seed": 1})");
  const std::unique_ptr<ClosedLoop> loop = parse_invariance_spec(j, "spec.json").closed_loop();
  TrajectoryIntegrator integrator(*loop, {}, IntegratorOptions{});
  const TrajectoryResult r = integrator.run(Eigen::VectorXd::Ones(1), 0.0, 2.0);
  ASSERT_EQ(r.status, TrajectoryStatus::kFailed);
  EXPECT_LT(r.t_end, 1.0 + 1e-6);
  EXPECT_NE(r.message.find("the solution may escape to infinity in finite time"), std::string::npos) << r.message;
}

TEST(InvarianceSpec, SafetyFilterIsCertified) {
  const InvarianceSpec s = load_invariance_spec(kData + "di_filter.spec.json");
  const InvarianceReport r = run_invariance(s, 2);
  const Json j = r.to_json();
  ASSERT_EQ(r.status, ObligationStatus::kCertified) << j.dump(2);
  ASSERT_EQ(j["conditions"].size(), 4u);
  const char* names[] = {kConditionInitial, kConditionUnsafe, kConditionInvariance, kConditionReach};
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(j["conditions"][k]["name"], names[k]);
    EXPECT_EQ(j["conditions"][k]["status"], "certified");
    EXPECT_EQ(j["conditions"][k]["samples"], 300);
    EXPECT_NEAR(j["conditions"][k]["epsilon"].get<double>(), std::log(1e3) / 300.0, 1e-15);
  }
  EXPECT_TRUE(j["counterexample"].is_null());
}

TEST(InvarianceSpec, WithoutTheFilterTheCounterexampleIsTimedExactly) {
  const InvarianceSpec s = load_invariance_spec(kData + "di_nofilter.spec.json");
  const InvarianceReport r = run_invariance(s, 2);
  ASSERT_EQ(r.status, ObligationStatus::kRefuted);
  ASSERT_TRUE(r.counterexample.has_value());
  EXPECT_EQ(r.counterexample_condition, kConditionInvariance);
  EXPECT_EQ(r.conditions[3].status, ObligationStatus::kRefuted);  // it also reaches the unsafe set
  // u = 1: phi(t) = t^2/2 + (v0 + 0.5) t + phi0 crosses zero at t*.
  const Counterexample& c = *r.counterexample;
  const double p0 = c.initial_state[0], v0 = c.initial_state[1];
  const double phi0 = p0 - 0.8 + 0.5 * v0, b = v0 + 0.5;
  const double t_star = -b + std::sqrt(b * b - 2.0 * phi0);
  EXPECT_NEAR(c.time, t_star, 1e-7 / std::max(t_star + b, 1e-3));  // rtol 1e-9 state error / phi_dot
  EXPECT_NEAR(c.value, 0.0, 1e-7);
}

// BDF with the dense and the KLU linear solver (both fed the symbolic Jacobian of the spec) find the same
// crossing as Adams to within the integration tolerance.
TEST(InvarianceSpec, StiffSolversAgreeOnTheCounterexample) {
  Json j = load("di_nofilter.spec.json");
  const InvarianceReport adams = run_invariance(parse_invariance_spec(j, "spec"), 1);
  ASSERT_TRUE(adams.counterexample.has_value());
  for (const char* method : {"bdf_dense", "bdf_klu"}) {
    j["integrator"]["method"] = method;
    const InvarianceReport r = run_invariance(parse_invariance_spec(j, "spec"), 1);
    ASSERT_EQ(r.status, ObligationStatus::kRefuted) << method;
    ASSERT_TRUE(r.counterexample.has_value());
    EXPECT_EQ(r.counterexample->initial_state, adams.counterexample->initial_state) << method;  // same sample
    EXPECT_NEAR(r.counterexample->time, adams.counterexample->time, 1e-6) << method;
  }
}

TEST(InvarianceSpec, WrongSafetyIndexIsRefuted) {
  const InvarianceReport r = run_invariance(load_invariance_spec(kData + "di_wrong_index.spec.json"), 2);
  EXPECT_EQ(r.status, ObligationStatus::kRefuted);
  EXPECT_EQ(r.conditions[0].status, ObligationStatus::kCertified);
  EXPECT_EQ(r.conditions[1].status, ObligationStatus::kCertified);
  EXPECT_EQ(r.conditions[2].status, ObligationStatus::kRefuted);  // p - 0.8 ignores the velocity
  EXPECT_EQ(r.counterexample_condition, kConditionInvariance);
}

// The same filter run as a sampled-data controller (zero-order hold, "period"): at 50 ms it still keeps
// {phi <= 0} invariant on the region; at 300 ms a held input overshoots within one period. With u held from the
// tick at t = 0, phi(t) = phi0 + (v0 + u/2) t + u t^2 / 2 until the next tick.
TEST(InvarianceSpec, SampledDataFilterHoldsFastAndBreaksSlow) {
  const InvarianceSpec fast = load_invariance_spec(kData + "di_filter_zoh_fast.spec.json");
  EXPECT_EQ(fast.closed_loop()->time_model(), TimeModel::kSampledData);
  EXPECT_EQ(run_invariance(fast, 2).status, ObligationStatus::kCertified);
  const InvarianceReport slow = run_invariance(load_invariance_spec(kData + "di_filter_zoh_slow.spec.json"), 2);
  ASSERT_EQ(slow.status, ObligationStatus::kRefuted);
  ASSERT_EQ(slow.counterexample_condition, kConditionInvariance);
  const Counterexample& c = *slow.counterexample;
  const double p0 = c.initial_state[0], v0 = c.initial_state[1], phi0 = p0 - 0.8 + 0.5 * v0;
  const double u = std::min(1.0, 2.0 * (-0.1 - 2.0 * phi0 - v0));
  const double a = u / 2.0, b = v0 + u / 2.0;
  const double t_star = (-b + std::sqrt(b * b - 4.0 * a * phi0)) / (2.0 * a);
  ASSERT_LT(t_star, 0.3);  // within the first period
  EXPECT_NEAR(c.time, t_star, 1e-7 / std::max(2.0 * a * t_star + b, 1e-3));
}

TEST(InvarianceSpec, ExhaustedStepBudgetIsInconclusiveWithTheReason) {
  const InvarianceReport r = run_invariance(load_invariance_spec(kData + "budget_exhausted.spec.json"), 2);
  EXPECT_EQ(r.status, ObligationStatus::kInconclusive);
  EXPECT_EQ(r.conditions[0].status, ObligationStatus::kCertified);
  EXPECT_EQ(r.conditions[1].status, ObligationStatus::kCertified);
  EXPECT_EQ(r.conditions[2].status, ObligationStatus::kInconclusive);
  EXPECT_NE(r.conditions[2].message.find("too much work"), std::string::npos) << r.conditions[2].message;
  EXPECT_EQ(exit_code_of(r.status), 3);
}

TEST(InvarianceSpec, DiscreteMapWithComplementUnsafeSet) {
  const InvarianceReport r = run_invariance(load_invariance_spec(kData + "discrete_contraction.spec.json"), 1);
  EXPECT_EQ(r.status, ObligationStatus::kCertified) << r.to_json().dump(2);
}

TEST(InvarianceSpec, ResultsAreBitwiseIdenticalForOneAndTwoThreads) {
  for (const char* name : {"di_filter.spec.json", "di_nofilter.spec.json"}) {
    const InvarianceSpec s = load_invariance_spec(kData + name);
    Json a = run_invariance(s, 1).to_json(), b = run_invariance(s, 2).to_json();
    EXPECT_EQ(b["timings"]["threads"], 2);
    a.erase("timings");
    b.erase("timings");
    EXPECT_EQ(a.dump(), b.dump()) << name;
  }
}

// A half-plane unsafe set without a region: the documented default region (the initial box grown 4 times,
// joined with that box centred on the boundary point nearest the initial set's centre, and with the boxes of
// bounded union members), the half-space's margin, and the errors that name the field.
TEST(InvarianceSpec, HalfSpacesAndTheDefaultRegion) {
  const Json base = read_json_file("tasks/examples/pendulum_lqr_halfplane.spec.json");
  const InvarianceSpec s = parse_invariance_spec(base, "pendulum");
  EXPECT_EQ(s.region_rule, kRegionDefaultHalfspace);
  Eigen::VectorXd lo, hi;
  s.region->bounding_box(lo, hi);
  EXPECT_TRUE(lo.isApprox(Eigen::Vector2d(-0.8, -2.6), 1e-15)) << lo.transpose();
  EXPECT_TRUE(hi.isApprox(Eigen::Vector2d(1.8, 2.6), 1e-15)) << hi.transpose();
  const double inside[2] = {1.5, 0.0}, outside[2] = {0.9, 3.0};
  EXPECT_DOUBLE_EQ(s.unsafe_set->margin(inside), 0.5);
  EXPECT_FALSE(s.unsafe_set->contains(outside));

  Json j = base;
  j["unsafe_set"] = Json::parse(R"({"type": "union", "sets": [{"type": "halfspace", "normal": [2, 0], "offset": 2},
      {"type": "box", "lower": [-3, -1], "upper": [-2, 1]}]})");
  parse_invariance_spec(j, "spec.json").region->bounding_box(lo, hi);
  EXPECT_DOUBLE_EQ(lo[0], -3.0);  // the bounded member's box joins the region
  EXPECT_DOUBLE_EQ(hi[0], 1.8);

  j = base;
  j["initial_set"] = base["unsafe_set"];
  expect_rejected(j, {"field \"initial_set.type\"", "allowed only in unsafe_set"});
  j = base;
  j["unsafe_set"]["normal"] = {0, 0};
  expect_rejected(j, {"field \"unsafe_set.normal\"", "zero vector"});
  j = base;
  j["unsafe_set"]["complement"] = true;
  expect_rejected(j, {"field \"unsafe_set.complement\"", "unknown field"});
  j = base;
  j["unsafe_set"]["band"] = -1;
  expect_rejected(j, {"field \"unsafe_set.band\"", "must be > 0"});
  j = base;
  j["unsafe_set"] = Json{{"type", "union"}, {"complement", true}, {"sets", Json::array({base["unsafe_set"]})}};
  expect_rejected(j, {"field \"unsafe_set.sets[0].type\"", "outside complements"});
  j = base;
  j["region"] = Json::parse(R"({"type": "box", "lower": [-1, -1], "upper": [0.5, 1]})");
  expect_rejected(j, {"field \"unsafe_set\"", "does not meet"});
  j = base;
  j["cover"] = Json{{"max_boxes", 0}};
  expect_rejected(j, {"field \"cover.max_boxes\"", "integer >= 1"});
  j = base;
  j["cover"] = Json{{"max_box", 10}};
  expect_rejected(j, {"field \"cover.max_box\": unknown field"});
}

// boundary_fraction sets the band claim's sample count; 0 leaves only the uniform claim over {phi <= 0}.
TEST(InvarianceSpec, BandClaimHasItsOwnSamplesAndSeed) {
  Json j = load("di_filter.spec.json");
  const Json with = run_invariance(parse_invariance_spec(j, "spec"), 2).to_json();
  const Json& band = with["conditions"][2]["evidence"]["boundary_band"];
  EXPECT_EQ(band["evidence"]["statistics"]["samples"], 150);  // ceil(0.5 * 300)
  EXPECT_NE(band["evidence"]["statistics"]["seed"], with["conditions"][2]["evidence"]["statistics"]["seed"]);
  EXPECT_EQ(band["evidence"]["cover"]["set"], "{x in region : -0.05 <= phi <= 0}");
  j["boundary_fraction"] = 0.0;
  const Json without = run_invariance(parse_invariance_spec(j, "spec"), 2).to_json();
  EXPECT_FALSE(without["conditions"][2]["evidence"].contains("boundary_band"));
  EXPECT_EQ(without["conditions"][2]["status"], "certified");
}

}  // namespace
}  // namespace mcv::verify
