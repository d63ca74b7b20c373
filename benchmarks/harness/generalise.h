#pragma once
// `mcverify bench generalise --task T` (issue 12): one certified design of T run over the task's generalisation
// ranges. For every range (task file: generalisation.ranges) and trial, a perturbed task file is written (the
// range's parameter set to a seeded uniform draw from [lower, upper]; for the initial pole angle the initial set
// of sampled claims is widened to contain the new start), the design is certified afresh on that task (every
// obligation, the task's sample settings), the gate's re-deriving checker checks that certificate, and only
// then the design runs on the perturbed plant and its success criterion is evaluated. With --design the design is
// never changed: the table says how far one certified design generalises, and that nothing uncertified ran.
// With --designer instead (the original study's protocol: a new design per perturbed scene, the new attributes
// in the prompt) every trial is a full synthesis of the perturbed task by that designer, exactly as
// `mcverify synthesize --certify` runs it (dialogues, repair rounds, certification, gate, execution).
//
// Out folder: results.jsonl (one record per trial, range order), table.md, table.csv, bench.json, and
// trials/<parameter>/<trial>/{task.yaml, certificate.json} (--design) or
// trials/<parameter>/<mode>/<trial>/{task.yaml, transcript.jsonl, design.py, certificate.json} (--designer).

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "benchmarks/harness/designers.h"
#include "core/io.h"

namespace mcv::bench {

inline constexpr int kMaxGeneraliseTrials = 1000;

struct GeneraliseOptions {
  std::string task_file;
  std::string design_file;     // design.py of a certified design of the task; or, when empty:
  std::optional<DesignerSpec> designer;  // re-design every trial with this designer
  std::string mode = "full";   // the re-design's prompt mode
  std::string prompts_dir;     // "" : the installed prompts
  int trials = 0;              // per range; 0: the task file's generalisation.trials
  std::uint64_t seed = 1;
  int jobs = 1;
  std::string out;
  std::function<void(const std::string&)> progress;  // may be empty
};

struct GeneraliseRecord {
  std::string parameter;
  int trial = 0;
  double value = 0.0;
  std::uint64_t seed = 0;
  std::string task_sha256;
  bool certified = false, gate_open = false, executed = false;
  std::optional<bool> succeeded;
  std::string refuted, run_status, verdict;  // refuted: the refuted or inconclusive obligations, comma-separated
  std::string design_sha256;  // the trial's design (the re-design's; with --design the fixed one's)
  int answers = 0;            // re-design: designer answers of the synthesis (0 with --design)
  Json to_json() const;
};

struct GeneraliseRow {
  std::string parameter;
  double lower = 0.0, upper = 0.0;
  int trials = 0, certified = 0, executed = 0, succeeded = 0;
  std::string original;  // the original study's figure for this range ("" when mcverify has none)
};

struct GeneraliseSummary {
  std::vector<GeneraliseRecord> records;
  std::vector<GeneraliseRow> rows;
};

// Throws InputError for a task without generalisation ranges, an unreadable or non-compiling design, neither or both
// of design_file and designer, bad options.
GeneraliseSummary run_generalise(const GeneraliseOptions& options);

// The perturbed task file's text: `task_text` with `parameter` set to `value` (see above). Throws InputError for
// an unknown parameter.
std::string perturbed_task_text(const std::string& task_text, const std::string& parameter, double value);

}  // namespace mcv::bench
