#pragma once
// The designers a benchmark runs (`--designer`): the builtin offline designer, an LLM endpoint, or the replay of a
// previous benchmark's transcripts. Each trial gets a fresh designer that records every exchange into the trial's
// transcript (so a benchmark run with --designer llm can be replayed offline: --designer replay:ITS_OUT).

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "benchmarks/harness/trial.h"
#include "exec/task_spec.h"
#include "synth/chat.h"
#include "synth/faults.h"
#include "synth/llm_client.h"
#include "synth/transcript.h"

namespace mcv::bench {

// The fault model of `--designer faulty[:RATES]`: the builtin designer's answers with one seeded fault per trial
// (synth/faults.h). RATES: comma-separated KIND=RATE (rates in [0, 1], summing to at most 1; the rest of the
// probability is a trial without fault) and repair=P (the chance per reflection round that the designer sends the
// correct block after its faulty one; 0: a stubborn designer). Plain `faulty`: every kind equally likely, every
// trial faulty, repair=1.
struct FaultModel {
  std::vector<std::pair<std::string, double>> rates;  // kind -> probability per trial
  double repair = 1.0;
  // The kind of trial `seed` ("" for none).
  std::string pick(std::uint64_t seed) const;
};

struct DesignerSpec {
  enum class Kind { kBuiltin, kLlm, kReplay, kFaulty };
  Kind kind = Kind::kBuiltin;
  std::string text = "builtin";  // as given: builtin | llm | replay:DIR | faulty[:RATES]
  std::string replay_dir;        // kReplay: a previous benchmark's --out
  synth::LlmConfig llm;          // kLlm: the endpoint (the caller fills it from flags and environment)
  FaultModel faults;             // kFaulty

  // Throws InputError naming --designer and the accepted forms (unknown fault kinds with "did you mean").
  static DesignerSpec parse(const std::string& text);
};

// What a faulty trial's designer did (empty kind for other designers and fault-free trials).
struct FaultFacts {
  std::string kind, family;
  bool applied = false;   // at least one answer carried the fault
  bool repaired = false;  // a later answer carried the correct block
};

// Where a benchmark keeps trial `key`'s files (transcript.jsonl, design.py, certificate.json) under `out`.
std::string trial_dir(const std::string& out, const TrialKey& key);

// A trial's designer, recording into `transcript`.
class TrialDesigner {
 public:
  // The designer gets the conversation and nothing else (no task object): what it uses must reach any designer.
  // `seed`: the trial's (faulty: which fault, where, and the repair draws).
  TrialDesigner(const DesignerSpec& spec, const TrialKey& key, std::uint64_t seed, synth::TranscriptWriter& transcript,
                const std::string& prompts_dir);
  ~TrialDesigner();
  synth::ChatSource& source() { return *source_; }
  FaultFacts fault_facts() const;

 private:
  std::unique_ptr<synth::ChatSource> inner_;
  std::unique_ptr<synth::FaultyDesigner> faulty_;
  std::unique_ptr<synth::ChatSource> source_;
};

}  // namespace mcv::bench
