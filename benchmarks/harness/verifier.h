#pragma once
// `mcverify bench verifier` (issue 12): the verifier-ablation table, mcverify's own. A seeded population of
// faulty designs (a certified design of the task with one fault of synth/faults.h seeded into one step, the kinds
// in turn, the site by the seed) and of copies of the correct design, each
//   1. compiled (a fault the compiler stops is recorded as such),
//   2. verified: every obligation its templates and the task bring, with the task's full sample counts drawn
//      from the member's own seed (so repeated designs are independent verification trials),
//   3. executed on the simulated plant whatever the verdict (the sandbox, never a robot): the ground truth of
//      whether the design would have failed;
//   4. when every obligation certified it: run from `fresh` further states drawn i.i.d. from the task's
//      initial-state set on a stream no certificate uses, a ground truth for the sampled claims' bound (the
//      run from the task's initial state is itself part of task_success, so step 3 alone cannot show an escape
//      of the sampled bound).
// From these: which obligations refute which fault kinds; for each obligation, how many faulty designs would
// have reached execution and failed had that obligation been left out (all the others certified); faulty designs
// that every obligation let through and that then failed (goal: 0); false refutations of correct designs (goal: 0).
//
// Out folder: results.jsonl (one record per member), table.md, table.csv, bench.json.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/io.h"

namespace mcv::bench {

inline constexpr int kMaxVerifierDesigns = 100000;

struct VerifierOptions {
  std::string task_file, design_file, out;
  int designs = 300;   // faulty members
  int correct = 30;    // copies of the correct design
  std::uint64_t seed = 1;
  int jobs = 1;
  // Seconds per obligation and for the sandbox run of each member: past it the obligation is inconclusive ("too
  // slow to check") and the run counts as failed (a controller that slow cannot keep its control rate).
  double budget = 60.0;
  int fresh = 10;      // fresh-start runs of each certified member (0: none)
};

struct VerifierRecord {
  int index = 0;
  std::string kind, family;  // "" for a correct design
  std::uint64_t seed = 0;
  bool compiled = false;
  std::string compile_error;
  std::map<std::string, std::string> obligations;  // name -> certified | refuted | inconclusive
  bool executed = false;     // the sandbox run happened (the design compiled)
  bool succeeded = false;    // ... and met the success criterion
  std::string run_status;
  int fresh_runs = 0, fresh_failures = 0;  // step 4 (certified members only)
  bool certified() const;
  Json to_json() const;
};

struct VerifierSummary {
  std::vector<VerifierRecord> records;
  std::string table_md;
};

// Throws InputError for bad options, an unreadable design or one that the task's fault kinds cannot be seeded into.
VerifierSummary run_verifier(const VerifierOptions& options);

// The tables of a population (exposed for tests).
std::string verifier_markdown(const std::vector<VerifierRecord>& records, const Json& manifest);
std::string verifier_csv(const std::vector<VerifierRecord>& records);

}  // namespace mcv::bench
