#pragma once
// The ablation tables (`mcverify bench ablation`): one row per task and prompt mode, aggregated from the trial
// records, as Markdown (table.md), CSV (table.csv) and an HTML page (index.html) that puts the original study's
// figures beside ours where mcverify has them, labelled as the original's.

#include <map>
#include <string>
#include <vector>

#include "benchmarks/harness/trial.h"
#include "core/io.h"

namespace mcv::bench {

struct AblationRow {
  std::string task, mode;
  int trials = 0;
  int design_judged = 0, design = 0;  // design stage: judged trials and admissible ones among them
  int implementation = 0, execution = 0;
  int certified = 0, unsafe_stopped = 0, errors = 0;
  int refuted_trials = 0;                  // trials with at least one refuted obligation
  std::map<std::string, int> refuted;      // obligation -> trials that refuted it
  double reflections_mean = 0.0;
  int reflections_max = 0;
};

// Per seeded fault kind (--designer faulty): what the pipeline did with the trials that carried it.
struct FaultRow {
  std::string kind, family;
  int trials = 0, applied = 0;
  int stopped = 0;            // applied, and nothing executed (the gate stayed closed)
  int repaired_succeeded = 0; // applied, repaired by the designer, certified, executed and succeeded
  int executed_failed = 0;    // applied, executed and failed: an unsafe design reached execution (goal: 0)
};
std::vector<FaultRow> aggregate_faults(const std::vector<TrialRecord>& records);

// Rows in the order tasks and modes first appear in `records`.
std::vector<AblationRow> aggregate(const std::vector<TrialRecord>& records);

// The run's description shown above the tables (designer, seed, version, task hashes): bench.json's content.
std::string ablation_markdown(const std::vector<AblationRow>& rows, const Json& manifest,
                              const std::vector<FaultRow>& faults = {});
std::string ablation_csv(const std::vector<AblationRow>& rows);
std::string ablation_html(const std::vector<AblationRow>& rows, const Json& manifest,
                          const std::vector<FaultRow>& faults = {});

}  // namespace mcv::bench
