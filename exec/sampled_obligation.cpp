#include "exec/sampled_obligation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>

#include "core/error.h"
#include "core/format.h"
#include "core/rng.h"
#include "core/stopwatch.h"
#include "verify/ensemble.h"

namespace mcv::exec {
namespace {

constexpr std::size_t kRecordedTrajectories = 20;  // sampled trajectories kept for the report's plots

// The state of sample `index` (exactly the column verify::sample_set draws).
Eigen::VectorXd sample_state(const verify::Set& set, std::uint64_t seed, std::size_t index) {
  Eigen::VectorXd x(set.dimension());
  Rng rng = sample_stream(seed, index);
  set.sample(rng, x.data());
  return x;
}

// One evaluation of `claim` at x: an outcome that could not be evaluated is never a pass, whatever the claim set
// `passed` to (every conclusion and audit below reads outcomes from here).
SampleOutcome evaluate_at(const SampledClaim& claim, SampleWorker& worker, const Eigen::VectorXd& x) {
  SampleOutcome o = claim.evaluate(worker, x);
  o.passed = o.passed && o.evaluated;
  return o;
}

// Evaluates the samples `indices` of `claim` on worker threads; outcome k belongs to indices[k].
std::vector<SampleOutcome> evaluate_samples(const SampledClaim& claim, const verify::Set& set, std::uint64_t seed,
                                            const std::vector<std::size_t>& indices, int threads) {
  std::vector<SampleOutcome> out(indices.size());
  std::vector<std::unique_ptr<SampleWorker>> workers(
      static_cast<std::size_t>(verify::resolve_threads(threads, indices.size())));
  verify::parallel_for(
      indices.size(), threads, [&](int w) { workers[static_cast<std::size_t>(w)] = claim.make_worker(); },
      [&](int w, std::size_t k) {
        out[k] = evaluate_at(claim, *workers[static_cast<std::size_t>(w)], sample_state(set, seed, indices[k]));
      });
  return out;
}

// The settings every sampled claim states: sampling, horizon, tolerance, stream, the set, the claim's own.
Json claim_settings(const CertificationContext& c, const SampledObligation& p, const verify::SamplingSettings& s,
                    const SampledClaim* claim) {
  Json j = s.to_json();
  j["confidence"] = 1.0 - s.beta;
  const ObligationSettings t = c.settings_of(p);
  j["horizon"] = t.horizon;
  if (p.has_tolerance()) j["tolerance"] = t.tolerance;
  j["stream"] = to_string(c.settings.stream);
  if (std::string(p.sample_stream()) != p.name())
    j["samples_of"] = std::string(p.sample_stream()) + " (the same i.i.d. states: each run simulated once for both)";
  j["initial_set"] = p.draws_scene() ? c.run_set_json() : c.initial_set_json();
  if (p.checks_initial_state()) j["initial_state_run"] = "the task's initial state, evaluated deterministically";
  if (claim)
    for (const auto& [k, v] : claim->settings.items()) j[k] = v;
  return j;
}

void record_trajectories(CertificationContext& c, const SampledClaim& claim, const std::vector<SampleOutcome>& out) {
  SampledTaskTrajectories& s = c.sampled_trajectories;
  s = {};
  s.times = claim.record_times;
  for (std::size_t i = 0; i < out.size() && s.states.size() < kRecordedTrajectories; ++i) {
    if (out[i].task_states.size() == 0) continue;
    s.states.push_back(out[i].task_states);
    s.labels.push_back("sample " + std::to_string(i));
  }
}

// `max_epsilon`: a passing claim is certified only with epsilon below it (verify::kMaxCertifiedEpsilon for the
// certificate's stream; dialogue evaluations at reduced counts screen and bound nothing, sampling_of).
// A failing or unevaluable run from the task's initial state (the state the gated run starts from) decides the
// verdict before the samples: the sampled bound cannot excuse the one run that will execute.
bool conclude_initial(verify::Obligation& ob, const std::optional<SampleOutcome>& initial, const Eigen::VectorXd& x) {
  if (!initial) return false;
  ob.evidence["initial_state_run"] = Json{{"passed", initial->passed}, {"value", initial->value}};
  if (initial->passed) return false;
  ob.status = initial->evaluated ? verify::ObligationStatus::kRefuted : verify::ObligationStatus::kInconclusive;
  ob.message = std::string("the run from the task's initial state ") +
               (initial->evaluated ? "fails: " : "could not be evaluated: ") + initial->what;
  if (initial->evaluated) {
    verify::Counterexample c;
    c.initial_state = x;
    c.time = initial->time;
    c.value = initial->value;
    c.what = initial->what;
    c.state = initial->state;
    ob.counterexample = c;
  }
  return true;
}

// Where a sampled obligation draws from: the claim's own set, the run set or the initial-state set; the initial
// state it also evaluates; the set in words; a sample's scene values in words ("" for none).
const verify::Set& set_of(const SampledObligation& p, const SampledClaim& claim, const CertificationContext& c) {
  if (claim.sample_set()) return *claim.sample_set();
  return p.draws_scene() ? *c.run_set : *c.initial_set;
}

const Eigen::VectorXd& initial_of(const SampledObligation& p, const CertificationContext& c) {
  return p.draws_scene() ? c.x_init_run : c.x_init;
}

std::string set_words(const SampledObligation& p, const SampledClaim& claim, const CertificationContext& c) {
  std::string s = claim.set_text();
  if (claim.sample_set() || !p.draws_scene() || c.task.uncertainty.empty()) return s;
  s += " with the scene's uncertain";
  for (std::size_t i = 0; i < c.task.uncertainty.size(); ++i) {
    const GeneralisationRange& u = c.task.uncertainty[i];
    s += std::string(i ? "," : "") + " " + u.parameter + " in [" + format_number(u.lower) + ", " +
         format_number(u.upper) + "]";
  }
  return s;
}

std::string scene_words(const CertificationContext& c, const Eigen::VectorXd& x) {
  if (x.size() <= c.n || c.task.uncertainty.empty()) return "";
  std::string s = " (scene:";
  for (std::size_t i = 0; i < c.task.uncertainty.size(); ++i)
    s += std::string(i ? "," : "") + " " + c.task.uncertainty[i].parameter + " = " +
         format_number(x[c.n + static_cast<Eigen::Index>(i)]);
  return s + ")";
}

void conclude(verify::Obligation& ob, const std::vector<SampleOutcome>& out, const SampledClaim& claim,
              const verify::SamplingSettings& s, const Eigen::MatrixXd& X0, double max_epsilon,
              const std::optional<SampleOutcome>& initial, const Eigen::VectorXd& x_init, const std::string& set_text,
              const CertificationContext& context) {
  std::size_t passed = 0;
  std::optional<std::size_t> first_bad, first_fail;
  Json flags = Json::array(), values = Json::array();
  double worst = 0.0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    flags.push_back(out[i].passed);
    values.push_back(out[i].value);
    worst = std::max(worst, out[i].value);
    if (out[i].passed) ++passed;
    else if (!out[i].evaluated && !first_fail) first_fail = i;
    else if (out[i].evaluated && !first_bad) first_bad = i;
  }
  const verify::SampleStatistics st = verify::make_statistics(s.samples, passed, s.seed, s.beta);
  ob.evidence = claim.evidence;
  ob.evidence["statistics"] = st.to_json();
  ob.evidence["outcomes"] = Json{{"passed", flags}, {"values", values}};
  ob.evidence["max_value"] = worst;
  if (conclude_initial(ob, initial, x_init)) return;
  if (first_bad) {
    const SampleOutcome& o = out[*first_bad];
    verify::Counterexample c;
    c.initial_state = X0.col(static_cast<Eigen::Index>(*first_bad));
    c.time = o.time;
    c.value = o.value;
    c.what = o.what;
    c.state = o.state;
    ob.counterexample = c;
    ob.status = verify::ObligationStatus::kRefuted;
    ob.message = "sample " + std::to_string(*first_bad) + " of " + std::to_string(s.samples) +
                 scene_words(context, c.initial_state) + ": " + o.what;
  } else if (first_fail) {
    ob.status = verify::ObligationStatus::kInconclusive;
    ob.message = "sample " + std::to_string(*first_fail) + " could not be evaluated: " + out[*first_fail].what;
  } else if (!st.bounds_something(max_epsilon)) {
    ob.status = verify::ObligationStatus::kInconclusive;
    ob.message = claim.claim_text() + ": " + st.vacuous_reason(max_epsilon);
  } else {
    ob.status = verify::ObligationStatus::kCertified;
    ob.message = claim.claim_text() + ": " + (initial ? "the run from the task's initial state and " : "") + "all " +
                 std::to_string(s.samples) + " samples of " + set_text + " pass (epsilon " +
                 format_number(st.epsilon) + " at confidence " + format_number(1.0 - s.beta) + ")";
  }
}

}  // namespace

verify::Obligation SampledObligation::discharge(CertificationContext& context) const {
  Stopwatch clock;
  verify::Obligation ob;
  ob.name = name();
  const verify::SamplingSettings s = context.sampling_of(*this);
  std::string problem;
  const std::unique_ptr<SampledClaim> claim = prepare(context, problem);
  ob.settings = claim_settings(context, *this, s, claim.get());
  if (!claim) {
    ob.status = verify::ObligationStatus::kInconclusive;
    ob.message = problem;
    ob.seconds = clock.seconds();
    return ob;
  }
  const verify::Set& set = set_of(*this, *claim, context);
  const Eigen::MatrixXd X0 = verify::sample_set(set, s.samples, s.seed);
  std::vector<std::size_t> all(s.samples);
  std::iota(all.begin(), all.end(), std::size_t{0});
  const std::vector<SampleOutcome> out = evaluate_samples(*claim, set, s.seed, all, s.threads);
  if (records_trajectories()) record_trajectories(context, *claim, out);
  std::optional<SampleOutcome> initial;
  if (checks_initial_state()) initial = evaluate_at(*claim, *claim->make_worker(), initial_of(*this, context));
  const double max_epsilon = context.settings.stream == SampleStream::kCertificate
                                 ? verify::kMaxCertifiedEpsilon
                                 : std::numeric_limits<double>::infinity();
  conclude(ob, out, *claim, s, X0, max_epsilon, initial, initial_of(*this, context), set_words(*this, *claim, context),
           context);
  ob.seconds = clock.seconds();
  return ob;
}

namespace {

// The samples the checker re-simulates: at least `fraction` of N and at least `minimum`, drawn with the audit seed.
std::vector<std::size_t> audit_indices(std::size_t N, const AuditOptions& audit) {
  const std::size_t m = std::min(
      N, std::max(audit.minimum, static_cast<std::size_t>(std::ceil(audit.fraction * static_cast<double>(N)))));
  std::vector<std::size_t> all(N);
  std::iota(all.begin(), all.end(), std::size_t{0});
  Rng rng(audit.seed);
  std::shuffle(all.begin(), all.end(), rng);
  all.resize(m);
  std::sort(all.begin(), all.end());
  return all;
}

bool values_agree(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  return std::abs(a - b) <= kAuditRelTol * std::max({1e-9, std::abs(a), std::abs(b)});
}

// The run from the task's initial state is deterministic and cheap: the checker always re-simulates it.
void recheck_initial(const SampledClaim& claim, const Eigen::VectorXd& x_init, const Json& ev, const std::string& n,
                     Recheck& r) {
  const Json stored = ev.value("initial_state_run", Json());
  if (!stored.is_object() || stored.value("passed", Json()) != Json(true) || !stored.value("value", Json()).is_number()) {
    r.mismatches.push_back(n + ": evidence.initial_state_run must record a passing run from the task's initial state");
    return;
  }
  const SampleOutcome again = evaluate_at(claim, *claim.make_worker(), x_init);
  if (!again.passed || !values_agree(stored["value"].get<double>(), again.value))
    r.mismatches.push_back(n + ": the run from the task's initial state re-simulated " +
                           (again.passed ? "passes" : "fails") + " with value " + format_number(again.value) +
                           ", the certificate records a pass with value " + format_number(stored["value"].get<double>()) +
                           (again.what.empty() ? "" : " (" + again.what + ")"));
}

}  // namespace

Recheck SampledObligation::recheck(CertificationContext& context, const verify::Obligation& stored,
                                   const AuditOptions& audit) const {
  Recheck r;
  const std::string n = name();
  auto fail = [&](const std::string& m) { r.mismatches.push_back(n + ": " + m); };
  const verify::SamplingSettings own = context.sampling_of(*this);
  const Json& ss = stored.settings;
  auto count = [&](const char* key) {
    return ss.contains(key) && (ss[key].is_number_unsigned() ||
                                (ss[key].is_number_integer() && ss[key].get<std::int64_t>() >= 0));
  };
  if (!count("samples") || !count("seed") || !ss.contains("beta") || !ss["beta"].is_number()) {
    fail("settings lack samples, beta or seed (non-negative integers and a number)");
    return r;
  }
  verify::SamplingSettings s = own;
  s.samples = ss["samples"].get<std::size_t>();
  s.beta = ss["beta"].get<double>();
  if (s.samples < own.samples)
    fail(std::to_string(s.samples) + " samples, the task requires at least " + std::to_string(own.samples));
  if (!(s.beta > 0.0 && s.beta <= own.beta * (1.0 + 1e-12)))
    fail("confidence " + format_number(1.0 - s.beta) + ", the task requires at least " + format_number(1.0 - own.beta));
  if (ss["seed"].get<std::uint64_t>() != own.seed)
    fail("seed " + ss["seed"].dump() + " is not the certificate seed " + std::to_string(own.seed) +
         " derived from the design's and the task's SHA-256 (samples must be drawn after the design was fixed, "
         "from a stream no dialogue used)");
  if (!r.mismatches.empty()) return r;
  std::string problem;
  const std::unique_ptr<SampledClaim> claim = prepare(context, problem);
  if (!claim) {
    fail("the claim cannot be made for this design: " + problem);
    return r;
  }
  for (const std::string& d : evidence_differences(ss, claim_settings(context, *this, s, claim.get()), n + ".settings"))
    r.mismatches.push_back(d);
  const Json& ev = stored.evidence;
  for (const auto& [key, value] : claim->evidence.items())
    for (const std::string& d : evidence_differences(ev.value(key, Json()), value, n + ".evidence." + key))
      r.mismatches.push_back(d);
  const Json passed = ev.contains("outcomes") ? ev["outcomes"].value("passed", Json()) : Json();
  const Json values = ev.contains("outcomes") ? ev["outcomes"].value("values", Json()) : Json();
  if (!passed.is_array() || !values.is_array() || passed.size() != s.samples || values.size() != s.samples) {
    fail("evidence.outcomes must hold " + std::to_string(s.samples) + " sample outcomes");
    return r;
  }
  for (std::size_t i = 0; i < s.samples; ++i)
    if (passed[i] != Json(true)) {
      fail("sample " + std::to_string(i) + " did not pass");
      return r;
    }
  const double epsilon = verify::sample_bound_epsilon(s.samples, s.beta);
  const Json stat = ev.value("statistics", Json::object());
  if (stat.value("samples", Json()) != Json(s.samples) || stat.value("passed", Json()) != Json(s.samples) ||
      !stat.value("epsilon", Json()).is_number() || !values_agree(stat["epsilon"].get<double>(), epsilon))
    fail("statistics do not state N = " + std::to_string(s.samples) +
         " passing samples with epsilon = ln(1/beta)/N = " + format_number(epsilon));
  if (!(epsilon < verify::kMaxCertifiedEpsilon))
    fail("epsilon = ln(1/beta)/N = " + format_number(epsilon) + " >= " +
         format_number(verify::kMaxCertifiedEpsilon) + ": the bound says nothing, so the claim is not certified");
  if (checks_initial_state()) recheck_initial(*claim, initial_of(*this, context), ev, n, r);
  if (!r.mismatches.empty()) return r;

  const std::vector<std::size_t> idx = audit_indices(s.samples, audit);
  const verify::Set& set = set_of(*this, *claim, context);
  const std::vector<SampleOutcome> again = evaluate_samples(*claim, set, s.seed, idx, audit.threads);
  for (std::size_t k = 0; k < idx.size(); ++k) {
    const double v = values[idx[k]].is_number() ? values[idx[k]].get<double>() : NAN;
    if (!again[k].passed || !values_agree(v, again[k].value))
      fail("audit: sample " + std::to_string(idx[k]) + " re-simulated " + (again[k].passed ? "passes" : "fails") +
           " with value " + format_number(again[k].value) + ", the certificate records a pass with value " +
           format_number(v) + (again[k].what.empty() ? "" : " (" + again[k].what + ")"));
  }
  if (r.mismatches.empty()) {
    std::string list;
    for (std::size_t i : idx) list += (list.empty() ? "" : ",") + std::to_string(i);
    r.verified.push_back(n + ": " + (checks_initial_state() ? "the run from the task's initial state re-simulated: "
                                                              "passes and agrees; " : "") +
                         std::to_string(s.samples) +
                         " samples of " + set_words(*this, *claim, context) + " from the certificate seed, all passing (epsilon " +
                         format_number(epsilon) + " recomputed, confidence " + format_number(1.0 - s.beta) +
                         "); audit re-simulated " + std::to_string(idx.size()) + " samples chosen with audit seed " +
                         std::to_string(audit.seed) + " [" + list + "]: agree");
  }
  return r;
}

}  // namespace mcv::exec
