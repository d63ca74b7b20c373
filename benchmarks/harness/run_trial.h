#pragma once
// Runs one ablation trial (trial.h): the synthesis with certification, the gate and the gated execution, exactly
// as `mcverify synthesize --certify` does, and its record. The trial's files (transcript.jsonl, design.py,
// certificate.json) are written into trial_dir(out, key) through an OutputFolder (all or nothing).

#include <string>

#include "benchmarks/harness/designers.h"
#include "benchmarks/harness/trial.h"
#include "exec/task_spec.h"

namespace mcv::bench {

struct BenchTask {
  exec::TaskSpec spec;
  std::string text;  // the task file's text (hashed into certificates)
};

struct TrialSettings {
  DesignerSpec designer;
  std::string prompts_dir;      // "" : the installed prompts
  std::string out;              // the benchmark's --out
  int certify_threads = 0;      // worker threads of each trial's sampled obligations (never changes results)
  int max_reflections = 3, max_parameter_rounds = 4;
};

// Throws InputError for unusable prompts or task (bad input for every trial) and Interrupted; a designer or
// service failure (ServiceError) ends the trial with `error` set and exit code 4.
TrialRecord run_trial(const BenchTask& task, const TrialKey& key, std::uint64_t seed, const TrialSettings& settings);

// The stages of a record from its synthesis (exposed for tests).
struct StageFacts {
  bool compiled = false;
  std::string task_model_kind, task_controller, tracking_controller;
};
// The design stage (null when not judged) and its note, for a design of `facts` in `mode`.
std::optional<bool> judge_design_stage(const exec::TaskSpec& task, const std::string& mode, const StageFacts& facts,
                                       std::string& note);

}  // namespace mcv::bench
