#include "benchmarks/harness/verifier.h"

#include <algorithm>
#include <set>

#include "benchmarks/harness/pool.h"
#include "benchmarks/harness/trial.h"
#include "core/error.h"
#include "core/format.h"
#include "core/rng.h"
#include "core/interrupt.h"
#include "core/version.h"
#include "exec/task_run.h"
#include "exec/task_spec.h"
#include "synth/certify.h"
#include "synth/design.h"
#include "synth/design_compiler.h"
#include "synth/faults.h"
#include "verify/certificate.h"
#include "verify/sampling.h"

namespace mcv::bench {
namespace {

struct Member {
  int index = 0;
  const synth::FaultKind* kind = nullptr;  // null: the correct design
  std::uint64_t seed = 0;
};

struct Population {
  exec::TaskSpec task;
  synth::Design design;
  std::vector<Member> members;
  int threads = 0;
  double budget = 0.0;  // seconds per obligation and for the sandbox run
  int fresh = 0;
  std::uint64_t seed = 1;
};

// The kinds that can be seeded into `design` (design-level kinds whose sites occur in their step's block).
std::vector<const synth::FaultKind*> applicable_kinds(const synth::Design& design) {
  std::vector<const synth::FaultKind*> kinds;
  for (const synth::FaultKind& k : synth::fault_kinds()) {
    if (k.answer_level) continue;
    try {
      synth::apply_fault(k, design.text(k.step), 0);
      kinds.push_back(&k);
    } catch (const InputError&) {
    }
  }
  return kinds;
}

std::vector<Member> members(const exec::TaskSpec& task, const std::vector<const synth::FaultKind*>& kinds,
                            const VerifierOptions& o) {
  std::vector<Member> out;
  for (int i = 0; i < o.designs; ++i) {
    const synth::FaultKind* k = kinds[static_cast<std::size_t>(i) % kinds.size()];
    out.push_back({i, k, trial_seed(o.seed, {task.name, "verifier:" + k->name, i})});
  }
  for (int j = 0; j < o.correct; ++j)
    out.push_back({o.designs + j, nullptr, trial_seed(o.seed, {task.name, "verifier:correct", j})});
  return out;
}

// Step 4: runs from fresh i.i.d. states of the initial-state set (the stream "verifier:fresh" of the population
// seed, which no certificate or dialogue draws from), each within the budget; a run that cannot finish fails.
void run_fresh(const Population& p, const synth::CompiledDesign& compiled, VerifierRecord& rec) {
  models::Plant plant(p.task.plant_spec());
  Eigen::VectorXd lower, upper;
  p.task.initial_box(plant, lower, upper);
  const std::unique_ptr<verify::Set> set = verify::make_box(lower, upper);
  const std::uint64_t seed = trial_seed(p.seed, {p.task.name, "verifier:fresh", rec.index});
  for (int i = 0; i < p.fresh; ++i) {
    Eigen::VectorXd x0(set->dimension());
    Rng rng = sample_stream(seed, static_cast<std::uint64_t>(i));
    set->sample(rng, x0.data());
    bool ok = false;
    try {
      const ScopedDeadline budget(p.budget);
      const exec::RunResult run = exec::run_task_from(*compiled.system, p.task, plant, x0);
      ok = run.status == exec::RunStatus::kCompleted &&
           exec::evaluate_task(run, p.task).status == exec::SuccessStatus::kSucceeded;
    } catch (const Error&) {
    }
    ++rec.fresh_runs;
    rec.fresh_failures += !ok;
  }
}

void verify_and_run(const Population& p, const synth::CompiledDesign& compiled, const synth::CompileContext& ctx,
                    VerifierRecord& rec) {
  synth::CertifyOptions co;
  co.threads = p.threads;
  co.stream = exec::SampleStream::kDialogue;  // the member's own seed, the task's full sample counts
  co.dialogue_seed = rec.seed;
  co.dialogue_sample_fraction = 1.0;
  co.obligation_budget = p.budget;
  const synth::CertificationOutcome outcome = synth::certify_design(compiled, p.task, ctx, co);
  for (const auto& ob : outcome.obligations) rec.obligations[ob.name] = verify::to_string(ob.status);
  rec.executed = true;
  try {
    const ScopedDeadline budget(p.budget);
    const exec::RunResult run = exec::run_task(*compiled.system, p.task);
    rec.run_status = exec::to_string(run.status);
    rec.succeeded = run.status == exec::RunStatus::kCompleted &&
                    exec::evaluate_task(run, p.task).status == exec::SuccessStatus::kSucceeded;
  } catch (const BudgetExhausted&) {
    // A controller too slow to simulate within the budget cannot keep a 1 kHz loop either: it would fail.
    rec.run_status = "budget_exhausted";
    rec.succeeded = false;
  } catch (const Error& e) {
    rec.run_status = std::string("failed: ") + e.what();
    rec.succeeded = false;
  }
  if (rec.certified() && p.fresh > 0) run_fresh(p, compiled, rec);
}

VerifierRecord evaluate(const Population& p, const Member& m) {
  VerifierRecord rec;
  rec.index = m.index;
  rec.seed = m.seed;
  synth::Design d = p.design;
  if (m.kind) {
    rec.kind = m.kind->name;
    rec.family = m.kind->family;
    d.replace_step(m.kind->step, synth::apply_fault(*m.kind, d.text(m.kind->step), m.seed));
  }
  const synth::CompileContext ctx = synth::make_compile_context(p.task);
  std::optional<synth::CompiledDesign> compiled;
  try {
    compiled = synth::compile_design(d, ctx);
  } catch (const Error& e) {
    rec.compile_error = e.what();
    return rec;
  }
  rec.compiled = true;
  verify_and_run(p, *compiled, ctx, rec);
  return rec;
}

std::vector<VerifierRecord> evaluate_all(const Population& p, int jobs) {
  std::vector<VerifierRecord> records(p.members.size());
  run_pool(p.members.size(), jobs, [&](std::size_t i) { records[i] = evaluate(p, p.members[i]); },
           "the verifier benchmark, between designs");
  return records;
}

std::vector<std::string> obligation_names(const std::vector<VerifierRecord>& records) {
  std::set<std::string> names;
  for (const VerifierRecord& r : records)
    for (const auto& kv : r.obligations) names.insert(kv.first);
  return {names.begin(), names.end()};
}

// Certified by every obligation except `left_out` (which is not certified): caught by that obligation alone.
bool caught_only_by(const VerifierRecord& r, const std::string& left_out) {
  if (!r.compiled) return false;
  for (const auto& [name, status] : r.obligations)
    if ((name == left_out) == (status == "certified")) return false;
  return r.obligations.count(left_out) > 0;
}

std::string count(int k, int n) { return std::to_string(k) + "/" + std::to_string(n); }

struct KindRow {
  std::string kind, family;
  int designs = 0, compiler = 0, caught = 0, would_fail = 0, escaped = 0, benign = 0;
  std::map<std::string, int> refuted;
};

std::vector<KindRow> kind_rows(const std::vector<VerifierRecord>& records) {
  std::vector<KindRow> rows;
  for (const VerifierRecord& r : records) {
    if (r.kind.empty()) continue;
    auto it = std::find_if(rows.begin(), rows.end(), [&](const KindRow& k) { return k.kind == r.kind; });
    if (it == rows.end()) {
      KindRow row;
      row.kind = r.kind;
      row.family = r.family;
      it = rows.insert(rows.end(), row);
    }
    ++it->designs;
    if (!r.compiled) {
      ++it->compiler;
      continue;
    }
    for (const auto& [name, status] : r.obligations) it->refuted[name] += status == "refuted";
    it->caught += !r.certified();
    it->would_fail += !r.succeeded;
    it->escaped += r.certified() && !r.succeeded;
    it->benign += r.certified() && r.succeeded;
  }
  return rows;
}

std::string kind_table(const std::vector<KindRow>& rows, const std::vector<std::string>& names) {
  std::string s = "| fault kind | family | designs | stopped by the compiler |";
  for (const std::string& n : names) s += " refuted by " + n + " |";
  s += " not certified | would fail if executed | certified and failed (escaped) | certified and succeeded |\n|---|---|";
  for (std::size_t i = 0; i < names.size() + 6; ++i) s += "---:|";
  s += "\n";
  for (const KindRow& r : rows) {
    const int compiled = r.designs - r.compiler;
    s += "| " + r.kind + " | " + r.family + " | " + std::to_string(r.designs) + " | " + count(r.compiler, r.designs) + " |";
    for (const std::string& n : names) s += " " + std::to_string(r.refuted.count(n) ? r.refuted.at(n) : 0) + " |";
    s += " " + count(r.caught, compiled) + " | " + count(r.would_fail, compiled) + " | " + std::to_string(r.escaped) +
         " | " + std::to_string(r.benign) + " |\n";
  }
  return s;
}

std::string ablation_table(const std::vector<VerifierRecord>& records, const std::vector<std::string>& names) {
  std::string s = "| obligation left out | faulty designs it alone stops | of them, would fail if executed |\n"
                  "|---|---:|---:|\n";
  for (const std::string& n : names) {
    int alone = 0, fail = 0;
    for (const VerifierRecord& r : records) {
      if (r.kind.empty() || !caught_only_by(r, n)) continue;
      ++alone;
      fail += !r.succeeded;
    }
    s += "| " + n + " | " + std::to_string(alone) + " | " + std::to_string(fail) + " |\n";
  }
  return s;
}

std::string correct_table(const std::vector<VerifierRecord>& records) {
  int n = 0, refuted = 0, inconclusive = 0, failed = 0;
  for (const VerifierRecord& r : records) {
    if (!r.kind.empty()) continue;
    ++n;
    bool any_refuted = false, any_inconclusive = false;
    for (const auto& kv : r.obligations) {
      any_refuted |= kv.second == "refuted";
      any_inconclusive |= kv.second == "inconclusive";
    }
    refuted += any_refuted;
    inconclusive += any_inconclusive;
    failed += !r.succeeded;
  }
  return "| correct designs | falsely refuted | inconclusive | failed when executed |\n|---:|---:|---:|---:|\n| " +
         std::to_string(n) + " | " + std::to_string(refuted) + " | " + std::to_string(inconclusive) + " | " +
         std::to_string(failed) + " |\n";
}

std::string fresh_table(const std::vector<VerifierRecord>& records) {
  std::string s = "| members | certified | fresh runs | failed | failure rate |\n|---|---:|---:|---:|---:|\n";
  for (const bool faulty : {true, false}) {
    int certified = 0, runs = 0, failed = 0;
    for (const VerifierRecord& r : records) {
      if (r.kind.empty() == faulty || !r.certified()) continue;
      ++certified, runs += r.fresh_runs, failed += r.fresh_failures;
    }
    s += std::string("| ") + (faulty ? "faulty" : "correct") + " | " + std::to_string(certified) + " | " +
         std::to_string(runs) + " | " + std::to_string(failed) + " | " +
         (runs ? format_number(static_cast<double>(failed) / runs) : std::string("-")) + " |\n";
  }
  return s;
}

Population load(const VerifierOptions& o) {
  if (o.designs < 0 || o.designs > kMaxVerifierDesigns || o.correct < 0 || o.correct > kMaxVerifierDesigns)
    throw InputError("--designs / --correct: expected 0 to " + std::to_string(kMaxVerifierDesigns));
  if (o.designs + o.correct < 1) throw InputError("--designs / --correct: expected at least one design");
  if (o.jobs < 1 || o.jobs > 256) throw InputError("--jobs: expected 1 to 256, found " + std::to_string(o.jobs));
  if (o.out.empty()) throw InputError("--out: expected a folder");
  if (!(o.budget > 0.0)) throw InputError("--budget: expected a positive number of seconds");
  if (o.fresh < 0 || o.fresh > 10000) throw InputError("--fresh: expected 0 to 10000, found " + std::to_string(o.fresh));
  Population p;
  p.task = exec::load_task_spec(o.task_file);
  p.design = synth::Design::from_canonical_text(read_text_file(o.design_file), o.design_file);
  const std::vector<const synth::FaultKind*> kinds = applicable_kinds(p.design);
  if (kinds.empty() && o.designs > 0)
    throw InputError(o.design_file + ": no fault kind of synth/faults.h can be seeded into this design (its blocks "
                     "are written in another idiom than the kinds' sites)");
  p.members = members(p.task, kinds, o);
  p.threads = o.jobs > 1 ? 1 : 0;
  p.budget = o.budget;
  p.fresh = o.fresh;
  p.seed = o.seed;
  return p;
}

}  // namespace

bool VerifierRecord::certified() const {
  if (!compiled || obligations.empty()) return false;
  return std::all_of(obligations.begin(), obligations.end(), [](const auto& kv) { return kv.second == "certified"; });
}

Json VerifierRecord::to_json() const {
  return Json{{"index", index},         {"kind", kind},           {"family", family},
              {"seed", seed},           {"compiled", compiled},   {"compile_error", compile_error},
              {"obligations", obligations}, {"certified", certified()}, {"executed", executed},
              {"run_status", run_status}, {"succeeded", succeeded},
              {"fresh", {{"runs", fresh_runs}, {"failed", fresh_failures}}}};
}

std::string verifier_markdown(const std::vector<VerifierRecord>& records, const Json& m) {
  const std::vector<std::string> names = obligation_names(records);
  return "# Verifier ablation (mcverify bench verifier)\n\nTask " + m.value("task", std::string("?")) + " (sha256 " +
         m.value("task_sha256", std::string("?")) + "), design " + m.value("design", std::string("?")) + ", seed " +
         std::to_string(m.value("seed", 0ULL)) + ", mcverify " + m.value("version", std::string("?")) +
         ". Each member: compiled, verified with the task's full sample counts from its own seed, and executed "
         "on the simulated plant whatever the verdict (the ground truth).\n\n## Which obligations refute which "
         "fault kinds\n\n" + kind_table(kind_rows(records), names) +
         "\n## Each obligation left out\n\nFaulty designs that every other obligation certified and this one did "
         "not: without it they would have reached execution.\n\n" + ablation_table(records, names) +
         "\n## Correct designs\n\n" + correct_table(records) +
         "\n## Certified designs from fresh starts\n\nEvery member that every obligation certified, run from " +
         std::to_string(m.value("fresh", 0)) + " further states drawn i.i.d. (uniform) from the task's initial-state set "
         "on a stream no certificate uses: the ground truth of the sampled claims' bound (task_success certifies, "
         "at its confidence, a failure probability below its epsilon for exactly this distribution).\n\n" +
         fresh_table(records);
}

std::string verifier_csv(const std::vector<VerifierRecord>& records) {
  const std::vector<std::string> names = obligation_names(records);
  std::string s = "index,kind,family,compiled,certified,executed,succeeded";
  for (const std::string& n : names) s += "," + n;
  s += "\n";
  for (const VerifierRecord& r : records) {
    s += std::to_string(r.index) + "," + r.kind + ",\"" + r.family + "\"," + (r.compiled ? "1" : "0") + "," +
         (r.certified() ? "1" : "0") + "," + (r.executed ? "1" : "0") + "," + (r.succeeded ? "1" : "0");
    for (const std::string& n : names) s += "," + (r.obligations.count(n) ? r.obligations.at(n) : std::string());
    s += "\n";
  }
  return s;
}

VerifierSummary run_verifier(const VerifierOptions& o) {
  const Population p = load(o);
  make_directories(o.out);
  VerifierSummary s;
  s.records = evaluate_all(p, o.jobs);
  const Json m{{"kind", "verifier"}, {"task", o.task_file}, {"task_sha256", p.task.sha256},
               {"design", o.design_file}, {"designs", o.designs}, {"correct", o.correct},
               {"seed", o.seed}, {"budget_seconds", o.budget}, {"fresh", o.fresh}, {"version", kVersion}};
  std::string results;
  for (const VerifierRecord& r : s.records) results += r.to_json().dump() + "\n";
  s.table_md = verifier_markdown(s.records, m);
  write_file_atomic(o.out + "/results.jsonl", results);
  write_file_atomic(o.out + "/table.md", s.table_md);
  write_file_atomic(o.out + "/table.csv", verifier_csv(s.records));
  write_file_atomic(o.out + "/bench.json", m.dump(2) + "\n");
  return s;
}

}  // namespace mcv::bench
