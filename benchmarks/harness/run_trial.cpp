#include "benchmarks/harness/run_trial.h"

#include "controllers/model_templates.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/io.h"
#include "core/output_folder.h"
#include "synth/synthesize.h"
#include "verify/certificate.h"

namespace mcv::bench {
namespace {

const std::vector<std::string> kTrialFiles = {"transcript.jsonl", "design.py", "certificate.json"};

synth::SynthesisOptions synthesis_options(const TrialKey& key, std::uint64_t seed, const TrialSettings& s) {
  synth::SynthesisOptions o;
  o.mode = synth::prompt_mode_from_string(key.mode);
  o.certify = true;
  o.max_reflections = s.max_reflections;
  o.max_parameter_rounds = s.max_parameter_rounds;
  o.prompts_dir = s.prompts_dir;
  o.certify_options.threads = s.certify_threads;
  o.certify_options.dialogue_seed = seed;
  o.gate.audit.seed = seed | 1u;  // 0 would draw a fresh audit seed at check time; the trial's is reproducible
  o.gate.audit.threads = s.certify_threads;
  return o;
}

StageFacts stage_facts(const synth::SynthesisResult& r) {
  StageFacts f;
  if (!r.compiled) return f;
  f.compiled = true;
  f.task_model_kind = controllers::model_kind(r.compiled->task_model);
  f.task_controller = r.compiled->task_controller_template.empty() ? "none" : r.compiled->task_controller_template;
  f.tracking_controller = r.compiled->tracking_controller_template;
  return f;
}

bool implementation_stage(const synth::SynthesisResult& r) {
  if (!r.compiled || !r.evaluation) return false;
  if (r.certificate)
    for (const auto& o : r.certificate->obligations)
      if (o.name == "interface" && o.status != verify::ObligationStatus::kCertified) return false;
  return r.evaluation->rollout.status == exec::RunStatus::kCompleted;
}

void fill_from_result(const BenchTask& task, const synth::SynthesisResult& r, TrialRecord& rec) {
  const StageFacts facts = stage_facts(r);
  if (facts.compiled)
    rec.strategy = {{"task_model", facts.task_model_kind},
                    {"task_controller", facts.task_controller},
                    {"tracking_controller", facts.tracking_controller}};
  rec.design = judge_design_stage(task.spec, rec.key.mode, facts, rec.design_note);
  rec.implementation = implementation_stage(r);
  if (r.certificate) {
    for (const auto& o : r.certificate->obligations) rec.obligations[o.name] = verify::to_string(o.status);
    rec.certified = r.certificate->status() == verify::ObligationStatus::kCertified;
    rec.design_sha256 = r.certificate->design_sha256;
  }
  rec.gate_open = r.gate_open;
  if (r.success) rec.succeeded = r.success->status == exec::SuccessStatus::kSucceeded;
  rec.execution = r.gate_open && rec.succeeded.value_or(false);
  for (const auto& d : r.dialogues) {
    rec.answers += d.rounds;
    rec.reflections += std::max(0, d.rounds - 1);
  }
  rec.unsafe_stopped = !r.gate_open && r.evaluation &&
                       (r.evaluation->rollout.status != exec::RunStatus::kCompleted ||
                        r.evaluation->success.status != exec::SuccessStatus::kSucceeded);
  rec.verdict = r.verdict;
  rec.exit_code = r.exit_code;
}

void write_trial_files(OutputFolder& folder, synth::TranscriptWriter& transcript, const synth::SynthesisResult& r) {
  std::vector<std::string> files = {"transcript.jsonl", "design.py"};
  write_file_atomic(folder.staged("design.py"), r.design_text);
  if (r.certificate) {
    write_file_atomic(folder.staged("certificate.json"), r.certificate->to_json().dump(2) + "\n");
    files.push_back("certificate.json");
  }
  check_interrupted("the writing of a trial's files");
  transcript.finish();
  folder.commit(files);
}

}  // namespace

std::optional<bool> judge_design_stage(const exec::TaskSpec& task, const std::string& mode, const StageFacts& facts,
                                       std::string& note) {
  if (mode == "api" || mode == "hierarchy") {
    note = "not judged: in the " + mode + " mode the designer chooses no templates (the strategy is code)";
    return std::nullopt;
  }
  if (task.admissible_strategies.empty()) {
    note = "not judged: the task file lists no admissible strategy";
    return std::nullopt;
  }
  if (!facts.compiled) {
    note = "the design does not compile, so it has no strategy";
    return false;
  }
  const std::string strategy = facts.task_model_kind + " model, " + facts.task_controller + ", " +
                               facts.tracking_controller;
  for (const auto& a : task.admissible_strategies) {
    if (!a.admits(facts.task_model_kind, facts.task_controller, facts.tracking_controller)) continue;
    note = "admissible: " + strategy + (a.why.empty() ? "" : " (" + a.why + ")");
    return true;
  }
  note = "not admissible: " + strategy + " is none of the task's admissible strategies";
  return false;
}

TrialRecord run_trial(const BenchTask& task, const TrialKey& key, std::uint64_t seed, const TrialSettings& settings) {
  TrialRecord rec;
  rec.key = key;
  rec.task_sha256 = task.spec.sha256;
  rec.seed = seed;
  rec.designer = settings.designer.text;
  OutputFolder folder(trial_dir(settings.out, key), kTrialFiles);
  synth::TranscriptWriter transcript(folder.staged("transcript.jsonl"), synth::TranscriptWriter::Mode::kTruncate);
  try {
    TrialDesigner designer(settings.designer, key, seed, transcript, settings.prompts_dir);
    rec.designer_detail = designer.source().describe();
    const synth::SynthesisResult r =
        synth::synthesize(task.spec, task.text, designer.source(), synthesis_options(key, seed, settings));
    fill_from_result(task, r, rec);
    const FaultFacts f = designer.fault_facts();
    rec.fault = f.kind, rec.fault_family = f.family, rec.fault_applied = f.applied, rec.fault_repaired = f.repaired;
    write_trial_files(folder, transcript, r);
  } catch (const ServiceError& e) {
    rec.error = e.what();
    rec.verdict = "designer failed: " + rec.error;
    rec.exit_code = static_cast<int>(ExitCode::kService);
  }
  return rec;
}

}  // namespace mcv::bench
