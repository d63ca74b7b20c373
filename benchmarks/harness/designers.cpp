#include "benchmarks/harness/designers.h"

#include <filesystem>
#include <random>

#include "core/error.h"
#include "synth/builtin_designer.h"
#include "synth/replay.h"

namespace mcv::bench {

namespace {

double rate_value(const std::string& item, const std::string& value) {
  std::size_t used = 0;
  double v = -1.0;
  try {
    v = std::stod(value, &used);
  } catch (const std::exception&) {
  }
  if (used != value.size() || !(v >= 0.0 && v <= 1.0))
    throw InputError("--designer faulty: \"" + item + "\": expected a probability in [0, 1] after \"=\"");
  return v;
}

FaultModel parse_fault_model(const std::string& rates) {
  FaultModel m;
  double total = 0.0;
  std::size_t start = 0;
  while (!rates.empty() && start <= rates.size()) {
    const std::size_t end = std::min(rates.find(',', start), rates.size());
    const std::string item = rates.substr(start, end - start);
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos)
      throw InputError("--designer faulty: \"" + item + "\": expected KIND=RATE or repair=P");
    const std::string name = item.substr(0, eq);
    const double v = rate_value(item, item.substr(eq + 1));
    if (name == "repair") {
      m.repair = v;
    } else {
      m.rates.emplace_back(synth::find_fault(name).name, v);  // InputError with the kinds and "did you mean"
      total += v;
    }
    start = end + 1;
  }
  if (total > 1.0 + 1e-12) throw InputError("--designer faulty: the fault rates sum to more than 1");
  if (m.rates.empty())
    for (const synth::FaultKind& k : synth::fault_kinds())
      m.rates.emplace_back(k.name, 1.0 / static_cast<double>(synth::fault_kinds().size()));
  return m;
}

}  // namespace

std::string FaultModel::pick(std::uint64_t seed) const {
  std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ull);
  const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;
  double acc = 0.0;
  for (const auto& [kind, rate] : rates)
    if (u < (acc += rate)) return kind;
  return "";
}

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
  if (text == "faulty" || text.rfind("faulty:", 0) == 0) {
    s.kind = Kind::kFaulty;
    s.faults = parse_fault_model(text.size() > 7 ? text.substr(7) : "");
    return s;
  }
  throw InputError("--designer: expected builtin, llm, replay:DIR or faulty[:RATES], found \"" + text + "\"");
}

std::string trial_dir(const std::string& out, const TrialKey& key) {
  return (std::filesystem::path(out) / "trials" / key.task / key.mode / std::to_string(key.index)).string();
}

TrialDesigner::TrialDesigner(const DesignerSpec& spec, const TrialKey& key, std::uint64_t seed,
                             synth::TranscriptWriter& transcript, const std::string& prompts_dir) {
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
    case DesignerSpec::Kind::kFaulty:
      inner_ = std::make_unique<synth::BuiltinDesigner>(prompts_dir);
      if (const std::string kind = spec.faults.pick(seed); !kind.empty()) {
        const auto mode = spec.faults.repair > 0.0 ? synth::FaultyDesigner::Mode::kRepairing
                                                   : synth::FaultyDesigner::Mode::kStubborn;
        faulty_ = std::make_unique<synth::FaultyDesigner>(*inner_, synth::find_fault(kind), seed, mode,
                                                          spec.faults.repair > 0.0 ? spec.faults.repair : 1.0);
        source_ = std::make_unique<synth::RecordingSource>(*faulty_, transcript);
        return;
      }
      break;
  }
  source_ = std::make_unique<synth::RecordingSource>(*inner_, transcript);
}

FaultFacts TrialDesigner::fault_facts() const {
  FaultFacts f;
  if (!faulty_) return f;
  f.kind = faulty_->kind().name;
  f.family = faulty_->kind().family;
  f.applied = faulty_->faulty_answers() > 0;
  f.repaired = faulty_->repairs() > 0;
  return f;
}

TrialDesigner::~TrialDesigner() = default;

}  // namespace mcv::bench
