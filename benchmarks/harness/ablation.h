#pragma once
// `mcverify bench ablation` (issue 12): for every task, prompt mode and trial a full synthesis with certification
// (run_trial.h), run on --jobs threads and, under mpirun, across MPI ranks (mpi_ranks.h); each completed trial's
// record is appended to the rank's part file at once, so an interrupted run resumes where it stopped; at the end
// rank 0 merges every record into results.jsonl (plan order, atomic) and writes table.md, table.csv, index.html
// and bench.json (the run's designer, settings, seed, version and task hashes). The trial records do not depend
// on threads, ranks or resumption: the same command gives the same results.jsonl byte for byte.
//
// Out folder layout:
//   bench.json, results.jsonl, table.md, table.csv, index.html
//   trials/<task>/<mode>/<trial>/{transcript.jsonl, design.py, certificate.json}

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "benchmarks/harness/mpi_ranks.h"
#include "benchmarks/harness/run_trial.h"

namespace mcv::bench {

struct AblationOptions {
  std::vector<std::string> tasks;   // task names (tasks_dir/NAME.yaml) or task file paths
  std::vector<std::string> modes;   // api, hierarchy, template, full
  int trials = 10;                  // per task and mode, 1 .. kMaxTrials
  std::uint64_t seed = 1;
  int jobs = 1;                     // trials at once on this process (threads)
  std::string tasks_dir = "tasks";
  TrialSettings settings;           // designer, prompts, out, dialogue rounds
  // Progress lines (trials done, skipped, ETA); may be empty. Called from the rank's main thread only.
  std::function<void(const std::string&)> progress;
};

inline constexpr int kMaxTrials = 1000;

struct AblationSummary {
  int planned = 0, skipped = 0, ran = 0;  // ran: by this rank
  std::vector<TrialRecord> records;       // rank 0: every record, in results.jsonl order
};

// Validates the options (InputError naming the flag: unknown task with "did you mean", unknown mode, trials out
// of range, an --out that cannot be written, results in --out from a run with another designer or seed) before
// any trial runs. Returns the summary; rank 0 writes the outputs. Throws Interrupted when interrupted (the trials
// completed so far are kept for the next run).
AblationSummary run_ablation(const AblationOptions& options, const Ranks& ranks);

// The task file of a --tasks entry: a path (contains '/' or ends in .yaml) or tasks_dir/NAME.yaml. Throws
// InputError naming the entry, the known task names and the closest one.
std::string resolve_task_file(const std::string& entry, const std::string& tasks_dir);

}  // namespace mcv::bench
