#include "benchmarks/harness/designers.h"

#include <filesystem>

#include "core/error.h"
#include "synth/builtin_designer.h"
#include "synth/replay.h"

namespace mcv::bench {

DesignerSpec DesignerSpec::parse(const std::string& text) {
  DesignerSpec s;
  s.text = text;
  if (text == "builtin") return s;
  if (text == "llm") {
    s.kind = Kind::kLlm;
    return s;
  }
  if (text.rfind("replay:", 0) == 0) {
    s.kind = Kind::kReplay;
    s.replay_dir = text.substr(7);
    if (s.replay_dir.empty()) throw InputError("--designer replay:DIR: the folder is missing");
    if (!std::filesystem::is_directory(s.replay_dir))
      throw InputError("--designer replay:" + s.replay_dir + ": not a folder (expected the --out of a previous "
                       "benchmark run, which holds trials/<task>/<mode>/<trial>/transcript.jsonl)");
    return s;
  }
  throw InputError("--designer: expected builtin, llm or replay:DIR, found \"" + text + "\"");
}

std::string trial_dir(const std::string& out, const TrialKey& key) {
  return (std::filesystem::path(out) / "trials" / key.task / key.mode / std::to_string(key.index)).string();
}

TrialDesigner::TrialDesigner(const DesignerSpec& spec, const TrialKey& key, synth::TranscriptWriter& transcript,
                             const std::string& prompts_dir) {
  switch (spec.kind) {
    case DesignerSpec::Kind::kBuiltin:
      inner_ = std::make_unique<synth::BuiltinDesigner>(prompts_dir);
      break;
    case DesignerSpec::Kind::kReplay:
      inner_ = std::make_unique<synth::ReplaySource>(trial_dir(spec.replay_dir, key) + "/transcript.jsonl");
      break;
    case DesignerSpec::Kind::kLlm:
      source_ = std::make_unique<synth::LlmClient>(spec.llm, &transcript);  // records its own exchanges
      return;
  }
  source_ = std::make_unique<synth::RecordingSource>(*inner_, transcript);
}

TrialDesigner::~TrialDesigner() = default;

}  // namespace mcv::bench
