#include "benchmarks/harness/generalise.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "benchmarks/harness/pool.h"
#include "benchmarks/harness/run_trial.h"
#include "benchmarks/harness/trial.h"
#include "core/error.h"
#include "core/format.h"
#include "core/interrupt.h"
#include "core/version.h"
#include "exec/task_run.h"
#include "exec/task_spec.h"
#include "models/scene.h"
#include "synth/certify.h"
#include "synth/design.h"
#include "synth/design_compiler.h"
#include "synth/synthesize.h"
#include "verify/certificate.h"

namespace mcv::bench {
namespace {

namespace fs = std::filesystem;

std::string exact(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// The original study's generalisation figures (../shared/data/robots-and-scenes.md: "10 trials each, all
// succeeded in the original study" for balance); other tasks: none bundled.
std::string original_figure(const std::string& task, const std::string& parameter) {
  if (task == "balance" && (parameter == "pole_mass" || parameter == "cart_mass" || parameter == "initial_pole_angle"))
    return "10/10 succeeded";
  return "";
}

// A seeded uniform draw from [lower, upper] (53 random bits; independent of the library's distributions).
double draw(std::uint64_t seed, const exec::GeneralisationRange& r) {
  std::mt19937_64 rng(seed);
  const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;
  return r.lower + (r.upper - r.lower) * u;
}

// A re-designed trial's files: trials/<parameter>/<mode>/<index>/ (trial_dir's layout, the parameter in place of
// the task name), so that `--designer replay:OUT` of a previous sweep finds each trial's transcript.
TrialKey redesign_key(const std::string& mode, const std::string& parameter, int index) {
  return TrialKey{parameter, mode, index};
}

struct Trial {
  exec::GeneralisationRange range;
  int index = 0;
  std::uint64_t seed = 0;
  double value = 0.0;
};

struct Fixed {
  exec::TaskSpec task;
  std::string task_text, design_text, out;
  synth::Design design;
  std::optional<DesignerSpec> designer;  // set: re-design every trial (design/design_text unused)
  std::string mode, prompts_dir;
  int threads = 0;
};

std::string first_problems(const verify::Certificate& cert) {
  std::string s;
  for (const auto& o : cert.obligations)
    if (o.status != verify::ObligationStatus::kCertified)
      s += (s.empty() ? "" : ", ") + o.name + " " + verify::to_string(o.status);
  return s;
}

void execute(const Fixed& f, const exec::TaskSpec& spec, const std::string& text, const verify::Certificate& cert,
             const std::string& where, std::uint64_t seed, GeneraliseRecord& rec) {
  synth::GateOptions g;
  g.audit.seed = seed | 1u;
  g.audit.threads = f.threads;
  synth::GateReport gate = synth::check_design_certificate(cert.to_json(), where, f.design_text, spec, text, g);
  rec.gate_open = gate.ok();
  if (!rec.gate_open) {
    rec.verdict = "certified, but the gate's checker refused the certificate";
    return;
  }
  const exec::RunResult run = exec::run_task(*gate.compiled->system, spec);
  const exec::SuccessReport success = exec::evaluate_task(run, spec);
  rec.executed = true;
  rec.run_status = exec::to_string(run.status);
  rec.succeeded = success.status == exec::SuccessStatus::kSucceeded;
  rec.verdict = *rec.succeeded ? "certified and succeeded" : "certified, executed, failed";
  if (!*rec.succeeded)
    for (const auto& c : success.checks)
      if (!c.passed) rec.verdict += "; " + c.name + " " + c.detail;
}

// The original study's protocol: the perturbed task designed afresh (its attributes reach the designer through
// the prompts), certified, gated and executed by the same code path as `mcverify synthesize --certify`.
void redesign(const Fixed& f, const Trial& t, const exec::TaskSpec& spec, const std::string& text,
              GeneraliseRecord& rec) {
  TrialSettings s;
  s.designer = *f.designer;
  s.prompts_dir = f.prompts_dir;
  s.out = f.out;
  s.certify_threads = f.threads;
  const TrialRecord tr = run_trial(BenchTask{spec, text}, redesign_key(f.mode, t.range.parameter, t.index), t.seed, s);
  rec.certified = tr.certified;
  for (const auto& [name, status] : tr.obligations)
    if (status != "certified") rec.refuted += (rec.refuted.empty() ? "" : ", ") + name + " " + status;
  rec.gate_open = tr.gate_open;
  rec.executed = tr.succeeded.has_value();
  rec.succeeded = tr.succeeded;
  rec.design_sha256 = tr.design_sha256;
  rec.answers = tr.answers;
  rec.verdict = tr.verdict;
}

GeneraliseRecord run_one(const Fixed& f, const Trial& t) {
  GeneraliseRecord rec;
  rec.parameter = t.range.parameter;
  rec.trial = t.index;
  rec.value = t.value;
  rec.seed = t.seed;
  const fs::path dir = f.designer ? fs::path(trial_dir(f.out, redesign_key(f.mode, t.range.parameter, t.index)))
                                  : fs::path(f.out) / "trials" / t.range.parameter / std::to_string(t.index);
  fs::create_directories(dir);
  const std::string path = (dir / "task.yaml").string();
  const std::string text = perturbed_task_text(f.task_text, t.range.parameter, t.value);
  write_file_atomic(path, text);
  const exec::TaskSpec spec = exec::load_task_spec(path);
  rec.task_sha256 = spec.sha256;
  if (f.designer) {
    redesign(f, t, spec, text, rec);
    return rec;
  }
  rec.design_sha256 = verify::canonical_sha256(f.design_text);
  const synth::CompileContext ctx = synth::make_compile_context(spec);
  std::optional<synth::CompiledDesign> compiled;
  try {
    compiled = synth::compile_design(f.design, ctx);
  } catch (const Error& e) {
    rec.verdict = std::string("the design does not compile on this task: ") + e.what();
    return rec;
  }
  synth::CertifyOptions co;
  co.threads = f.threads;
  const synth::CertificationOutcome outcome = synth::certify_design(*compiled, spec, ctx, co);
  const verify::Certificate cert = verify::make_certificate(f.design_text, text, "bench generalise",
                                                            outcome.obligations, synth::certificate_extra(outcome, spec));
  write_file_atomic((dir / "certificate.json").string(), cert.to_json().dump(2) + "\n");
  rec.certified = cert.status() == verify::ObligationStatus::kCertified;
  rec.refuted = first_problems(cert);
  if (!rec.certified) {
    rec.verdict = "not certified (" + rec.refuted + "): nothing executed";
    return rec;
  }
  execute(f, spec, text, cert, path, t.seed, rec);
  return rec;
}

std::vector<Trial> plan(const Fixed& f, int trials, std::uint64_t seed) {
  std::vector<Trial> plan;
  for (const exec::GeneralisationRange& r : f.task.generalisation)
    for (int i = 0; i < trials; ++i) {
      Trial t{r, i, trial_seed(seed, {f.task.name, "generalise:" + r.parameter, i}), 0.0};
      t.value = draw(t.seed, r);
      plan.push_back(t);
    }
  return plan;
}

std::vector<GeneraliseRecord> run_all(const Fixed& f, const std::vector<Trial>& trials, const GeneraliseOptions& o) {
  std::vector<GeneraliseRecord> records(trials.size());
  run_pool(trials.size(), o.jobs, [&](std::size_t i) { records[i] = run_one(f, trials[i]); },
           "the generalisation benchmark, between trials");
  return records;
}

std::vector<GeneraliseRow> rows_of(const Fixed& f, const std::vector<GeneraliseRecord>& records) {
  std::vector<GeneraliseRow> rows;
  for (const exec::GeneralisationRange& r : f.task.generalisation) {
    GeneraliseRow row{r.parameter, r.lower, r.upper, 0, 0, 0, 0, original_figure(f.task.name, r.parameter)};
    for (const GeneraliseRecord& rec : records) {
      if (rec.parameter != r.parameter) continue;
      ++row.trials;
      row.certified += rec.certified;
      row.executed += rec.executed;
      row.succeeded += rec.succeeded.value_or(false);
    }
    rows.push_back(row);
  }
  return rows;
}

std::string table_markdown(const Fixed& f, const std::vector<GeneraliseRow>& rows, const Json& m) {
  const std::string what =
      f.designer ? "a new design per trial (mcverify bench generalise --designer)\n\nTask " + f.task.name + " (sha256 " +
                       f.task.sha256 + "), designer " + f.designer->text + ", mode " + f.mode + ", seed " +
                       std::to_string(m["seed"].get<std::uint64_t>()) + ", mcverify " + kVersion +
                       ". Each trial: the task with one parameter drawn uniformly from its range, designed afresh "
                       "by the designer from the prompts (which state the new attribute), certified, the "
                       "certificate checked by the gate, and only then executed."
                 : "one certified design (mcverify bench generalise)\n\nTask " + f.task.name + " (sha256 " +
                       f.task.sha256 + "), design " + m["design"].get<std::string>() + " (sha256 " +
                       m["design_sha256"].get<std::string>() + "), seed " +
                       std::to_string(m["seed"].get<std::uint64_t>()) + ", mcverify " + kVersion +
                       ". Each trial: the task with one parameter drawn uniformly from its range, the design "
                       "certified afresh on it, the certificate checked by the gate, and only then executed.";
  std::string s = "# Generalisation of " + what + "\n\n| parameter | range | trials | certified | executed | succeeded | original study |\n"
                  "|---|---|---:|---:|---:|---:|---|\n";
  for (const GeneraliseRow& r : rows)
    s += "| " + r.parameter + " | [" + format_number(r.lower) + ", " + format_number(r.upper) + "] | " +
         std::to_string(r.trials) + " | " + std::to_string(r.certified) + "/" + std::to_string(r.trials) + " | " +
         std::to_string(r.executed) + "/" + std::to_string(r.trials) + " | " + std::to_string(r.succeeded) + "/" +
         std::to_string(r.trials) + " | " + (r.original.empty() ? "not bundled" : r.original) + " |\n";
  return s + "\nThe original study's column is its reported outcome (robots-and-scenes.md), from its own designs by "
             "GPT-4 (re-designed per trial), labelled as such; it certified nothing, so only its success count "
             "compares.\n";
}

std::string table_csv(const std::vector<GeneraliseRow>& rows) {
  std::string s = "parameter,lower,upper,trials,certified,executed,succeeded,original\n";
  for (const GeneraliseRow& r : rows)
    s += r.parameter + "," + exact(r.lower) + "," + exact(r.upper) + "," + std::to_string(r.trials) + "," +
         std::to_string(r.certified) + "," + std::to_string(r.executed) + "," + std::to_string(r.succeeded) + "," +
         r.original + "\n";
  return s;
}

Fixed load(const GeneraliseOptions& o) {
  Fixed f;
  f.task = exec::load_task_spec(o.task_file);
  f.task_text = read_text_file(o.task_file);
  if (f.task.generalisation.empty())
    throw InputError(o.task_file + ": the task has no generalisation.ranges, so there is nothing to sweep");
  if (o.design_file.empty() == !o.designer)
    throw InputError("bench generalise: expected exactly one of --design FILE (one certified design, fixed) and "
                     "--designer D (a new design per trial)");
  if (o.designer) {
    f.designer = o.designer;
    f.mode = o.mode;
    synth::prompt_mode_from_string(o.mode);  // throws InputError for an unknown mode
    f.prompts_dir = o.prompts_dir;
  } else {
    f.design_text = read_text_file(o.design_file);
    f.design = synth::Design::from_canonical_text(f.design_text, o.design_file);
  }
  f.out = o.out;
  f.threads = o.jobs > 1 ? 1 : 0;
  return f;
}

}  // namespace

Json GeneraliseRecord::to_json() const {
  return Json{{"parameter", parameter}, {"trial", trial},         {"value", value},
              {"seed", seed},           {"task_sha256", task_sha256}, {"certified", certified},
              {"not_certified", refuted}, {"gate_open", gate_open}, {"executed", executed},
              {"run_status", run_status}, {"succeeded", succeeded ? Json(*succeeded) : Json(nullptr)},
              {"design_sha256", design_sha256}, {"answers", answers}, {"verdict", verdict}};
}

namespace {

// Where a scene parameter ("key" or "element.key") lives in a task file's scene: the element's key under scene:
// and the parameter of its kind.
struct SceneTarget {
  std::string element;
  const models::SceneElementKind* kind = nullptr;
  const models::SceneParameter* parameter = nullptr;
};

SceneTarget find_scene_target(const YAML::Node& scene, const std::string& parameter) {
  const std::size_t dot = parameter.find('.');
  const std::string element = dot == std::string::npos ? "" : parameter.substr(0, dot);
  const std::string key = dot == std::string::npos ? parameter : parameter.substr(dot + 1);
  if (scene.IsMap())
    for (const auto& kv : scene) {
      const std::string name = kv.first.Scalar();
      if (!element.empty() && name != element) continue;
      const models::SceneElementKind* kind = models::find_scene_element_kind(name);
      if (kind == nullptr) continue;
      if (const models::SceneParameter* p = kind->find(key); p != nullptr && !p->flag) return {name, kind, p};
    }
  throw InputError("generalisation parameter \"" + parameter + "\" is not one mcverify can vary in this task (" +
                   exec::kInitialPoleAngle + " or a numeric parameter of one of its scene elements)");
}

// The element as the task file states it (the kind's defaults where it states nothing). The file was loaded
// (validated) before, so every stated value reads.
std::shared_ptr<models::SceneElement> stated_element(const YAML::Node& node, const models::SceneElementKind& kind) {
  std::shared_ptr<models::SceneElement> e = kind.make();
  for (const models::SceneParameter& p : kind.parameters)
    if (const YAML::Node v = node[p.key]; v.IsDefined() && v.IsScalar())
      p.set(*e, p.flag ? (v.as<bool>() ? 1.0 : 0.0) : v.as<double>());
  return e;
}

// Sets the scene parameter to `value` and whatever the element adjusts with it (SceneElement::admit_trial_value),
// in the YAML; returns the adjustment in words.
std::string set_scene_parameter(YAML::Node& root, const std::string& parameter, double value) {
  const SceneTarget t = find_scene_target(root["scene"], parameter);
  YAML::Node node = root["scene"][t.element];
  const std::shared_ptr<models::SceneElement> e = stated_element(node, *t.kind);
  std::vector<double> before;
  for (const models::SceneParameter& p : t.kind->parameters) before.push_back(p.get(*e));
  t.parameter->set(*e, value);
  const std::string adjusted = e->admit_trial_value(t.parameter->key);
  for (std::size_t i = 0; i < t.kind->parameters.size(); ++i) {
    const models::SceneParameter& p = t.kind->parameters[i];
    const double v = p.get(*e);
    if (v == before[i] && p.key != t.parameter->key) continue;
    if (p.flag) node[p.key] = v != 0.0;
    else node[p.key] = exact(v);
  }
  return adjusted;
}

}  // namespace

std::string perturbed_task_text(const std::string& task_text, const std::string& parameter, double value) {
  YAML::Node root = YAML::Load(task_text);
  std::string adjusted;
  if (parameter == exec::kInitialPoleAngle) {
    const std::string pole = root["success"]["pole_joint"] ? root["success"]["pole_joint"].as<std::string>() : "PolePin";
    root["initial_state"]["joints"][pole] = exact(value);
    if (YAML::Node range = root["initial_set"]["joints"][pole]; range && range.IsSequence() && range.size() == 2) {
      // The sampled claims must draw from a set that contains the new start.
      range[0] = exact(std::min(range[0].as<double>(), -std::abs(value)));
      range[1] = exact(std::max(range[1].as<double>(), std::abs(value)));
    }
  } else {
    adjusted = set_scene_parameter(root, parameter, value);
  }
  // The description is the nominal task's prose; the statements generated from the scene and the initial state
  // (synth::task_in_words) carry the trial's values.
  if (root["description"] && root["description"].IsScalar())
    root["description"] = root["description"].as<std::string>() +
                          (root["description"].as<std::string>().empty() ? "" : "\n") +
                          "This is a generalisation trial of the task: where a number in this description differs "
                          "from the scene and initial-state statements that follow, those statements hold.";
  YAML::Emitter e;
  e << root;
  return "# Generated by mcverify bench generalise: " + parameter + " = " + exact(value) +
         (adjusted.empty() ? "" : " (" + adjusted + ")") + "\n" + e.c_str() + "\n";
}

GeneraliseSummary run_generalise(const GeneraliseOptions& o) {
  if (o.jobs < 1 || o.jobs > 256) throw InputError("--jobs: expected 1 to 256, found " + std::to_string(o.jobs));
  if (o.out.empty()) throw InputError("--out: expected a folder");
  const Fixed f = load(o);
  const int trials = o.trials > 0 ? o.trials : f.task.generalisation_trials;
  if (trials > kMaxGeneraliseTrials)
    throw InputError("--trials: expected at most " + std::to_string(kMaxGeneraliseTrials) + ", found " +
                     std::to_string(trials));
  make_directories(o.out);
  GeneraliseSummary s;
  s.records = run_all(f, plan(f, trials, o.seed), o);
  s.rows = rows_of(f, s.records);
  Json m{{"kind", "generalise"}, {"task", o.task_file}, {"task_sha256", f.task.sha256}, {"seed", o.seed},
         {"trials", trials}, {"version", kVersion}};
  if (f.designer) {
    m["designer"] = f.designer->text, m["mode"] = f.mode;
    m["designer_is_fault_model"] = f.designer->kind == DesignerSpec::Kind::kFaulty;
  } else {
    m["design"] = o.design_file, m["design_sha256"] = verify::canonical_sha256(f.design_text);
  }
  std::string results;
  for (const GeneraliseRecord& r : s.records) results += r.to_json().dump() + "\n";
  write_file_atomic(o.out + "/results.jsonl", results);
  write_file_atomic(o.out + "/table.md", table_markdown(f, s.rows, m));
  write_file_atomic(o.out + "/table.csv", table_csv(s.rows));
  write_file_atomic(o.out + "/bench.json", m.dump(2) + "\n");
  return s;
}

}  // namespace mcv::bench
