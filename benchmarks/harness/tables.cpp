#include "benchmarks/harness/tables.h"

#include <algorithm>
#include <cmath>

#include "core/format.h"

namespace mcv::bench {
namespace {

std::string fraction(int k, int n) { return std::to_string(k) + "/" + std::to_string(n); }

std::string design_cell(const AblationRow& r) {
  if (r.design_judged == 0) return "n/a";
  return fraction(r.design, r.design_judged) + (r.design_judged < r.trials ? " (of judged)" : "");
}

std::string refuted_text(const AblationRow& r) {
  if (r.refuted.empty()) return "none";
  std::string s;
  for (const auto& [name, k] : r.refuted) s += (s.empty() ? "" : ", ") + name + " " + std::to_string(k);
  return s;
}

std::string reflections_text(const AblationRow& r) {
  return format_number(std::round(r.reflections_mean * 100.0) / 100.0) + " (max " +
         std::to_string(r.reflections_max) + ")";
}

std::vector<std::vector<std::string>> cells(const std::vector<AblationRow>& rows) {
  std::vector<std::vector<std::string>> out;
  for (const AblationRow& r : rows)
    out.push_back({r.task, r.mode, std::to_string(r.trials), design_cell(r), fraction(r.implementation, r.trials),
                   fraction(r.execution, r.trials), fraction(r.certified, r.trials), refuted_text(r),
                   fraction(r.unsafe_stopped, r.trials), reflections_text(r), std::to_string(r.errors)});
  return out;
}

const std::vector<std::string> kHeader = {"task", "mode", "trials", "design", "implementation", "execution",
                                          "certified", "refuted obligations (trials)", "unsafe stopped by gate",
                                          "reflections mean (max)", "designer failures"};

std::string escape_html(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else if (c == '"') o += "&quot;";
    else o += c;
  }
  return o;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string o = "\"";
  for (char c : s) o += (c == '"') ? std::string("\"\"") : std::string(1, c);
  return o + "\"";
}

std::string run_description(const Json& m) {
  std::string s = "Designer: " + m.value("designer", std::string("?"));
  if (m.value("designer_is_fault_model", false)) s += " (a fault model standing in for an LLM, not an LLM)";
  s += "; seed " + std::to_string(m.value("seed", 0ULL)) + "; trials per task and mode " +
       std::to_string(m.value("trials", 0)) + "; mcverify " + m.value("version", std::string("?")) + ".";
  if (m.contains("tasks"))
    for (const auto& [name, sha] : m["tasks"].items()) s += " Task " + name + ": sha256 " + sha.get<std::string>() + ".";
  return s;
}

const char* kStagesText =
    "Stages, defined mechanically: design = the strategy (task model kind, task controller, tracking controller) "
    "is one of the task file's admissible_strategies (n/a in the api and hierarchy modes, where the designer "
    "chooses no templates); implementation = the design compiles, its interface obligation (when it brings one) is "
    "certified and its rollout on the simulated plant runs to the end; execution = certified, the gate's "
    "re-deriving checker accepts the certificate and the gated run meets the success criterion. \"Unsafe stopped\" "
    "counts designs whose own simulated rollout fails that the gate kept from executing.";

const char* kOriginalText =
    "The original study (Meta-Control, CoRL 2024) measured these stages with GPT-4 and expert judgement of the "
    "design stage. Its ablation figures are not bundled with mcverify (no copy of them is available to this offline "
    "build), so no column of theirs is shown here; to measure the same stages with an LLM, run the same command with "
    "--designer llm (an OpenAI-compatible endpoint: --llm-base-url, --llm-model). The builtin designer is a rule-based "
    "expert, not an LLM: its figures say what the pipeline does with a competent designer, not what GPT-4 does.";

std::string fault_markdown(const std::vector<FaultRow>& rows) {
  if (rows.empty()) return "";
  std::string s = "\n## Seeded faults (--designer faulty: a fault model standing in for an LLM, not an LLM)\n\n"
                  "| fault kind | family | trials | fault applied | stopped before execution | repaired, certified, "
                  "succeeded | executed and failed |\n|---|---|---:|---:|---:|---:|---:|\n";
  for (const FaultRow& r : rows)
    s += "| " + r.kind + " | " + r.family + " | " + std::to_string(r.trials) + " | " + fraction(r.applied, r.trials) +
         " | " + fraction(r.stopped, r.applied) + " | " + fraction(r.repaired_succeeded, r.applied) + " | " +
         std::to_string(r.executed_failed) + " |\n";
  return s + "\nA fault not applied: the mode's answers hold no site of that kind (e.g. a task-model fault in the "
             "api mode, which has no task model). \"Executed and failed\" counts faulty designs that reached "
             "execution and missed the success criterion: an unsafe design the gate let through (goal 0).\n";
}

}  // namespace

std::vector<FaultRow> aggregate_faults(const std::vector<TrialRecord>& records) {
  std::vector<FaultRow> rows;
  for (const TrialRecord& t : records) {
    if (t.fault.empty()) continue;
    auto it = std::find_if(rows.begin(), rows.end(), [&](const FaultRow& r) { return r.kind == t.fault; });
    if (it == rows.end()) it = rows.insert(rows.end(), FaultRow{t.fault, t.fault_family});
    ++it->trials;
    if (!t.fault_applied) continue;
    ++it->applied;
    it->stopped += !t.gate_open;
    it->repaired_succeeded += t.fault_repaired && t.execution;
    it->executed_failed += t.gate_open && !t.succeeded.value_or(false);
  }
  return rows;
}

std::vector<AblationRow> aggregate(const std::vector<TrialRecord>& records) {
  std::vector<AblationRow> rows;
  std::vector<int> reflections_sum;
  for (const TrialRecord& t : records) {
    auto it = std::find_if(rows.begin(), rows.end(),
                           [&](const AblationRow& r) { return r.task == t.key.task && r.mode == t.key.mode; });
    if (it == rows.end()) {
      rows.push_back({});
      rows.back().task = t.key.task;
      rows.back().mode = t.key.mode;
      reflections_sum.push_back(0);
      it = rows.end() - 1;
    }
    AblationRow& r = *it;
    ++r.trials;
    if (t.design) ++r.design_judged, r.design += *t.design ? 1 : 0;
    r.implementation += t.implementation;
    r.execution += t.execution;
    r.certified += t.certified;
    r.unsafe_stopped += t.unsafe_stopped;
    r.errors += !t.error.empty();
    const std::vector<std::string> refuted = t.refuted();
    r.refuted_trials += !refuted.empty();
    for (const std::string& name : refuted) ++r.refuted[name];
    reflections_sum[static_cast<std::size_t>(it - rows.begin())] += t.reflections;
    r.reflections_max = std::max(r.reflections_max, t.reflections);
  }
  for (std::size_t i = 0; i < rows.size(); ++i)
    rows[i].reflections_mean = static_cast<double>(reflections_sum[i]) / rows[i].trials;
  return rows;
}

std::string ablation_markdown(const std::vector<AblationRow>& rows, const Json& manifest,
                              const std::vector<FaultRow>& faults) {
  std::string s = "# Ablation (mcverify bench ablation)\n\n" + run_description(manifest) + "\n\n";
  for (std::size_t i = 0; i < kHeader.size(); ++i) s += "| " + kHeader[i] + " ";
  s += "|\n";
  for (std::size_t i = 0; i < kHeader.size(); ++i) s += (i < 3 ? "|---" : "|---:");
  s += "|\n";
  for (const auto& row : cells(rows)) {
    for (const std::string& c : row) s += "| " + c + " ";
    s += "|\n";
  }
  return s + fault_markdown(faults) + "\n" + kStagesText + "\n\n" + kOriginalText + "\n";
}

std::string ablation_csv(const std::vector<AblationRow>& rows) {
  std::string s = "task,mode,trials,design_judged,design,implementation,execution,certified,refuted_trials,"
                  "unsafe_stopped,reflections_mean,reflections_max,designer_failures,refuted_by_obligation\n";
  for (const AblationRow& r : rows) {
    s += csv_field(r.task) + "," + r.mode + "," + std::to_string(r.trials) + "," + std::to_string(r.design_judged) +
         "," + std::to_string(r.design) + "," + std::to_string(r.implementation) + "," + std::to_string(r.execution) +
         "," + std::to_string(r.certified) + "," + std::to_string(r.refuted_trials) + "," +
         std::to_string(r.unsafe_stopped) + "," + format_number(r.reflections_mean) + "," +
         std::to_string(r.reflections_max) + "," + std::to_string(r.errors) + "," +
         csv_field(r.refuted.empty() ? "" : refuted_text(r)) + "\n";
  }
  return s;
}

std::string ablation_html(const std::vector<AblationRow>& rows, const Json& manifest,
                          const std::vector<FaultRow>& faults) {
  std::string s = "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>mcverify ablation</title>\n"
                  "<style>body{font-family:sans-serif;max-width:70em;margin:2em auto}table{border-collapse:collapse}"
                  "td,th{border:1px solid #999;padding:0.3em 0.6em;text-align:right}td:first-child,td:nth-child(2)"
                  "{text-align:left}</style></head><body>\n<h1>Ablation (mcverify bench ablation)</h1>\n<p>" +
                  escape_html(run_description(manifest)) + "</p>\n<h2>mcverify (this run)</h2>\n<table><tr>";
  for (const std::string& h : kHeader) s += "<th>" + escape_html(h) + "</th>";
  s += "</tr>\n";
  for (const auto& row : cells(rows)) {
    s += "<tr>";
    for (const std::string& c : row) s += "<td>" + escape_html(c) + "</td>";
    s += "</tr>\n";
  }
  s += "</table>\n";
  if (!faults.empty()) {
    s += "<h2>Seeded faults (a fault model standing in for an LLM, not an LLM)</h2>\n<table><tr><th>fault kind</th>"
         "<th>family</th><th>trials</th><th>applied</th><th>stopped before execution</th><th>repaired, certified, "
         "succeeded</th><th>executed and failed</th></tr>\n";
    for (const FaultRow& r : faults)
      s += "<tr><td>" + escape_html(r.kind) + "</td><td>" + escape_html(r.family) + "</td><td>" +
           std::to_string(r.trials) + "</td><td>" + std::to_string(r.applied) + "</td><td>" +
           std::to_string(r.stopped) + "</td><td>" + std::to_string(r.repaired_succeeded) + "</td><td>" +
           std::to_string(r.executed_failed) + "</td></tr>\n";
    s += "</table>\n";
  }
  s += "<p>" + escape_html(kStagesText) + "</p>\n<h2>The original study</h2>\n<p>" +
       escape_html(kOriginalText) + "</p>\n</body></html>\n";
  return s;
}

}  // namespace mcv::bench
