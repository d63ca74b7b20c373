#include "benchmarks/harness/trial.h"

#include "core/error.h"
#include "core/hash.h"

namespace mcv::bench {

std::string TrialKey::id() const { return task + "/" + mode + "/" + std::to_string(index); }

std::vector<std::string> TrialRecord::refuted() const {
  std::vector<std::string> names;
  for (const auto& [name, status] : obligations)
    if (status == "refuted") names.push_back(name);
  return names;
}

namespace {

Json optional_bool(const std::optional<bool>& b) { return b ? Json(*b) : Json(nullptr); }

template <typename T>
T field(const Json& j, const char* name, const std::string& where) {
  if (!j.contains(name)) throw InputError(where + ": field \"" + name + "\" is missing");
  try {
    return j.at(name).get<T>();
  } catch (const Json::exception&) {
    throw InputError(where + ": field \"" + name + "\" has the wrong type");
  }
}

std::optional<bool> optional_bool_field(const Json& j, const char* name, const std::string& where) {
  if (!j.contains(name)) throw InputError(where + ": field \"" + name + "\" is missing");
  if (j.at(name).is_null()) return std::nullopt;
  return field<bool>(j, name, where);
}

}  // namespace

Json TrialRecord::to_json() const {
  return Json{{"task", key.task},
              {"mode", key.mode},
              {"trial", key.index},
              {"task_sha256", task_sha256},
              {"seed", seed},
              {"designer", designer},
              {"designer_detail", designer_detail},
              {"stages", {{"design", optional_bool(design)}, {"implementation", implementation},
                          {"execution", execution}}},
              {"design_note", design_note},
              {"strategy", strategy},
              {"obligations", obligations},
              {"certified", certified},
              {"gate_open", gate_open},
              {"succeeded", optional_bool(succeeded)},
              {"answers", answers},
              {"reflections", reflections},
              {"unsafe_stopped", unsafe_stopped},
              {"design_sha256", design_sha256},
              {"verdict", verdict},
              {"exit_code", exit_code},
              {"error", error},
              {"fault", {{"kind", fault}, {"family", fault_family}, {"applied", fault_applied},
                         {"repaired", fault_repaired}}}};
}

TrialRecord TrialRecord::from_json(const Json& j, const std::string& where) {
  if (!j.is_object()) throw InputError(where + ": expected a JSON object");
  TrialRecord r;
  r.key.task = field<std::string>(j, "task", where);
  r.key.mode = field<std::string>(j, "mode", where);
  r.key.index = field<int>(j, "trial", where);
  r.task_sha256 = field<std::string>(j, "task_sha256", where);
  r.seed = field<std::uint64_t>(j, "seed", where);
  r.designer = field<std::string>(j, "designer", where);
  r.designer_detail = field<std::string>(j, "designer_detail", where);
  const Json stages = field<Json>(j, "stages", where);
  r.design = optional_bool_field(stages, "design", where + ": stages");
  r.implementation = field<bool>(stages, "implementation", where + ": stages");
  r.execution = field<bool>(stages, "execution", where + ": stages");
  r.design_note = field<std::string>(j, "design_note", where);
  r.strategy = field<std::map<std::string, std::string>>(j, "strategy", where);
  r.obligations = field<std::map<std::string, std::string>>(j, "obligations", where);
  r.certified = field<bool>(j, "certified", where);
  r.gate_open = field<bool>(j, "gate_open", where);
  r.succeeded = optional_bool_field(j, "succeeded", where);
  r.answers = field<int>(j, "answers", where);
  r.reflections = field<int>(j, "reflections", where);
  r.unsafe_stopped = field<bool>(j, "unsafe_stopped", where);
  r.design_sha256 = field<std::string>(j, "design_sha256", where);
  r.verdict = field<std::string>(j, "verdict", where);
  r.exit_code = field<int>(j, "exit_code", where);
  r.error = field<std::string>(j, "error", where);
  const Json fault = field<Json>(j, "fault", where);
  r.fault = field<std::string>(fault, "kind", where + ": fault");
  r.fault_family = field<std::string>(fault, "family", where + ": fault");
  r.fault_applied = field<bool>(fault, "applied", where + ": fault");
  r.fault_repaired = field<bool>(fault, "repaired", where + ": fault");
  return r;
}

std::uint64_t trial_seed(std::uint64_t bench_seed, const TrialKey& key) {
  const std::string hex = sha256_hex("mcverify-bench/" + std::to_string(bench_seed) + "/" + key.task +
                                                   "/" + key.mode + "/" + std::to_string(key.index));
  return std::stoull(hex.substr(0, 16), nullptr, 16);
}

}  // namespace mcv::bench
