#pragma once
// The designers a benchmark runs (`--designer`): the builtin offline designer, an LLM endpoint, or the replay of a
// previous benchmark's transcripts. Each trial gets a fresh designer that records every exchange into the trial's
// transcript (so a benchmark run with --designer llm can be replayed offline: --designer replay:ITS_OUT).

#include <memory>
#include <string>

#include "benchmarks/harness/trial.h"
#include "exec/task_spec.h"
#include "synth/chat.h"
#include "synth/llm_client.h"
#include "synth/transcript.h"

namespace mcv::bench {

struct DesignerSpec {
  enum class Kind { kBuiltin, kLlm, kReplay };
  Kind kind = Kind::kBuiltin;
  std::string text = "builtin";  // as given: builtin | llm | replay:DIR
  std::string replay_dir;        // kReplay: a previous benchmark's --out
  synth::LlmConfig llm;          // kLlm: the endpoint (the caller fills it from flags and environment)

  // Throws InputError naming --designer and the accepted forms.
  static DesignerSpec parse(const std::string& text);
};

// Where a benchmark keeps trial `key`'s files (transcript.jsonl, design.py, certificate.json) under `out`.
std::string trial_dir(const std::string& out, const TrialKey& key);

// A trial's designer, recording into `transcript`.
class TrialDesigner {
 public:
  // The designer gets the conversation and nothing else (no task object): what it uses must reach any designer.
  TrialDesigner(const DesignerSpec& spec, const TrialKey& key, synth::TranscriptWriter& transcript,
                const std::string& prompts_dir);
  ~TrialDesigner();
  synth::ChatSource& source() { return *source_; }

 private:
  std::unique_ptr<synth::ChatSource> inner_;
  std::unique_ptr<synth::ChatSource> source_;
};

}  // namespace mcv::bench
