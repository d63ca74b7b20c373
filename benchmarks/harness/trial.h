#pragma once
// One trial of the ablation benchmark (`mcverify bench ablation`, issue 12): a full synthesis of one task in one
// prompt mode by one designer with one seed, and what it shows at each of the original study's three stages,
// defined mechanically:
//   design          the strategy is admissible: the compiled design's task model kind, task controller and
//                   tracking controller are one of the task file's admissible_strategies (an expert's judgement
//                   made explicit). Not judged (null) in modes where the designer chooses no templates (api,
//                   hierarchy) or when the task lists no admissible strategy.
//   implementation  the design compiles, the interface obligation (when the design brings it) is certified, and
//                   the design's rollout on the simulated plant runs to the end without error;
//   execution       the design is certified, the gate's re-deriving checker accepts the certificate, and the gated
//                   run meets the task's success criterion.
// Plus what the original could not report: the obligations refuted, the reflection rounds used, and whether the
// gate stopped a design whose own simulated rollout fails (an unsafe design that never reached execution).
// A record holds nothing that depends on timing or on the machine, so that equal trials give equal lines.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/io.h"

namespace mcv::bench {

struct TrialKey {
  std::string task;  // task name (the task file's `name`)
  std::string mode;  // prompt mode: api, hierarchy, template, full
  int index = 0;     // 0-based trial number
  std::string id() const;  // "balance/full/3"
  bool operator==(const TrialKey& o) const { return task == o.task && mode == o.mode && index == o.index; }
};

struct TrialRecord {
  TrialKey key;
  std::string task_sha256;
  std::uint64_t seed = 0;        // the trial's seed (dialogue samples and the gate's audit)
  std::string designer;          // the designer spec ("builtin", "llm", "replay:DIR")
  std::string designer_detail;   // ChatSource::describe()
  std::optional<bool> design;    // the three stages (design: null when not judged)
  std::string design_note;       // why design is what it is
  bool implementation = false;
  bool execution = false;
  std::map<std::string, std::string> strategy;        // task_model, task_controller, tracking_controller
  std::map<std::string, std::string> obligations;     // name -> certified | refuted | inconclusive
  bool certified = false, gate_open = false;
  std::optional<bool> succeeded;  // the gated run's success (null when nothing executed)
  int answers = 0, reflections = 0;  // designer answers; answers beyond each dialogue's first
  bool unsafe_stopped = false;   // gate closed and the design's own simulated rollout failed or diverged
  std::string design_sha256, verdict;
  int exit_code = 1;
  std::string error;             // a designer/service failure that ended the trial ("" otherwise)
  // --designer faulty: the seeded fault of this trial ("" when none), whether an answer carried it and whether a
  // later answer repaired it.
  std::string fault, fault_family;
  bool fault_applied = false, fault_repaired = false;

  std::vector<std::string> refuted() const;  // obligation names with status refuted
  Json to_json() const;
  // Throws InputError naming `where` and the field for a malformed record.
  static TrialRecord from_json(const Json& j, const std::string& where);
};

// The trial's seed: the first 64 bits of SHA-256("mcverify-bench/<seed>/<task>/<mode>/<index>"), so trials are
// independent of each other and of how they are scheduled (threads, MPI ranks, resumption).
std::uint64_t trial_seed(std::uint64_t bench_seed, const TrialKey& key);

}  // namespace mcv::bench
