// The repair loop (issue 15): a designer served over the OpenAI-compatible protocol by a real HTTP server on
// 127.0.0.1 plays the builtin designer's answers with one seeded fault (synth/faults.h), stubborn or repairing,
// and the pipeline (dialogues, real Simbody, real CVODE, the gate) must end with a clear verdict: repaired
// designs certified and executed, stubborn ones never executed. The task is tests/synth/data/balance_quick.yaml.

#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "core/io.h"
#include "exec/task_spec.h"
#include "synth/builtin_designer.h"
#include "synth/faults.h"
#include "synth/llm_client.h"
#include "reports/synthesis_report.h"
#include "synth/replay.h"
#include "synth/synthesize.h"
#include "synth/transcript.h"
#include "test_servers.h"
#include "test_util.h"

namespace mcv::synth {
namespace {

using testing::ScriptedServer;
using testing::TempDir;

constexpr const char* kTask = testing::kQuickTask;

const exec::TaskSpec& task() { return testing::quick_task(); }
const std::string& task_text() { return testing::quick_task_text(); }

// Budgets of these tests: the slow converter needs many minutes per obligation; the correct design's slowest
// obligation of this quick task (task_success) needs about 10 s on a quiet core and was seen above 30 s on the
// loaded 2-core machine, so 120 s per obligation tells them apart with margin, and 700 s bounds the whole
// synthesis (the stubborn slow converter ends by it) inside ctest's 900 s.
SynthesisOptions options(bool certify = true, double time_budget = 700.0, double obligation_budget = 120.0) {
  SynthesisOptions o;
  o.certify = certify;
  o.certify_options.threads = 1;
  o.obligation_budget = obligation_budget;
  o.time_budget = time_budget;
  return o;
}

// A chat-completions server on 127.0.0.1 whose every answer comes from `source` (the conversation of the
// request as the client sent it).
ScriptedServer serve(ChatSource& source) {
  return ScriptedServer({}, [&source](const httplib::Request& req) -> std::optional<testing::Reply> {
    const nlohmann::json body = nlohmann::json::parse(req.body);
    const std::vector<Message> messages = messages_from_json(Json::parse(body.at("messages").dump()), "request");
    testing::Reply r;
    r.body = testing::completion_body(source.complete(messages));
    return r;
  });
}

struct FaultRun {
  SynthesisResult result;
  int faulty_answers = 0, repairs = 0, requests = 0;
  std::string transcript;
};

FaultRun run_with_fault(const std::string& kind, FaultyDesigner::Mode mode, const SynthesisOptions& o,
                        const std::string& transcript_path = "") {
  BuiltinDesigner builtin;
  FaultyDesigner faulty(builtin, find_fault(kind), 1, mode);
  ScriptedServer server = serve(faulty);
  std::optional<TempDir> dir;  // one TempDir per test: none when the caller's holds the transcript
  if (transcript_path.empty()) dir.emplace();
  const std::string path = transcript_path.empty() ? dir->file("transcript.jsonl") : transcript_path;
  TranscriptWriter writer(path, TranscriptWriter::Mode::kTruncate);
  LlmConfig config;
  config.base_url = server.base_url();
  config.model = "faulty-" + kind;
  config.max_attempts = 1;
  LlmClient client(config, &writer);
  FaultRun run;
  run.result = synthesize(task(), task_text(), client, o);
  writer.finish();
  run.faulty_answers = faulty.faulty_answers();
  run.repairs = faulty.repairs();
  run.requests = server.requests();
  run.transcript = read_text_file(path);
  return run;
}

std::string all_problems(const SynthesisResult& r) {
  std::string s;
  for (const auto& d : r.dialogues)
    for (const auto& p : d.problems) s += d.name + ": " + p + "\n";
  return s;
}

TEST(Faults, EveryKindChangesTheBuiltinDesignAndTheSeedPicksTheSite) {
  // The builtin design's answers, recorded without certification (dialogues and a rollout only).
  TempDir dir;
  const std::string path = dir.file("transcript.jsonl");
  {
    BuiltinDesigner builtin;
    TranscriptWriter writer(path, TranscriptWriter::Mode::kTruncate);
    RecordingSource source(builtin, writer);
    synthesize(task(), task_text(), source, options(false));
    writer.finish();
  }
  bool complete = false;
  std::vector<std::string> answers;
  for (const TranscriptEntry& e : read_transcript(path, &complete)) answers.push_back(e.response);
  ASSERT_GE(answers.size(), 5u);
  const std::string strategy = answers[0], data_flow = answers[2];
  std::vector<std::string> families;
  for (const FaultKind& k : fault_kinds()) {
    families.push_back(k.family);
    const std::string& answer =
        k.step == "task_converter" || k.step == "tracking_converter" ? data_flow : strategy;
    for (std::uint64_t seed = 0; seed < 4; ++seed) {
      bool changed = false;
      const std::string faulty = apply_fault_to_answer(k, answer, seed, &changed);
      EXPECT_TRUE(changed) << k.name << " seed " << seed;
      EXPECT_NE(faulty, answer) << k.name;
      EXPECT_EQ(faulty, apply_fault_to_answer(k, answer, seed)) << k.name << ": not deterministic";
    }
    EXPECT_THROW(apply_fault(k, "nothing to match here\n", 0), InputError) << k.name;
  }
  // Every family of the issue has at least one kind.
  for (const char* f : {"wrong sign", "swapped state order", "rotation/translation swapped", "degrees for radians",
                        "forbidden call", "missing format tag", "converter failing at the equilibrium",
                        "slow converter", "malformed strategy"})
    EXPECT_NE(std::find(families.begin(), families.end(), f), families.end()) << f;
  testing::expect_throw_containing<InputError>([] { find_fault("wrong_sing_model"); }, {"did you mean"});
}

// Cause 1 of the issue, offline: a data-flow dialogue whose first answer is refused and whose second is complete
// and correct, replayed from its transcript: the second answer replaces the blank tracking converter whole (its
// def tau must not survive) and is accepted.
TEST(Repair, ACompleteDataFlowAnswerAfterARefusedOneIsAcceptedOnReplay) {
  TempDir dir;
  const std::string path = dir.file("transcript.jsonl");
  const FaultRun recorded = run_with_fault("forbidden_call", FaultyDesigner::Mode::kRepairing, options(false), path);
  EXPECT_EQ(recorded.faulty_answers, 1);
  ReplaySource replay(path);
  const SynthesisResult r = synthesize(task(), task_text(), replay, options(false));
  EXPECT_TRUE(replay.exhausted());
  ASSERT_EQ(r.dialogues.size(), 3u);
  const auto& data_flow = r.dialogues[1];
  EXPECT_EQ(data_flow.rounds, 2);
  ASSERT_EQ(data_flow.problems.size(), 1u);
  EXPECT_NE(data_flow.problems[0].find("print"), std::string::npos) << data_flow.problems[0];
  EXPECT_NE(data_flow.problems[0].find("Answer 1 changed the steps task_converter, tracking_converter"),
            std::string::npos)
      << data_flow.problems[0];
  EXPECT_EQ(data_flow.accepted_steps, (std::vector<std::string>{"task_converter", "tracking_converter"}));
  EXPECT_EQ(r.design_text.find("def tau"), std::string::npos) << r.design_text;
  EXPECT_EQ(r.design_text.find("print"), std::string::npos);
}

// Cause 2: a strategy answer without any tag, then a reflection answer with one block: the steps never given
// are asked for again by name, with the first complaint repeated; a strategy never accepted stops the run
// before any request is spent on the blank design (cause 6).
TEST(Repair, AStepNeverGivenIsAskedForByNameAndARejectedStrategyStopsTheRun) {
  testing::Reply prose, partial;
  prose.body = testing::completion_body("I would use an LQR controller on a cart-pole model.");
  partial.body = testing::completion_body(
      "<task_model>\n```python\ntask_model = setup_placeholder_model()\n```\n");
  ScriptedServer server({prose, partial, partial, partial});
  LlmConfig config;
  config.base_url = server.base_url();
  config.model = "partial";
  config.max_attempts = 1;
  LlmClient client(config, nullptr);
  const SynthesisResult r = synthesize(task(), task_text(), client, options());
  EXPECT_EQ(server.requests(), 4);  // four strategy answers; no summary, no data flow, no parameters
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.verdict.find("stopped early"), std::string::npos) << r.verdict;
  EXPECT_FALSE(r.certificate.has_value());
  EXPECT_FALSE(r.run.has_value());
  ASSERT_EQ(r.dialogues.size(), 1u);
  const std::string third = server.received()[2].body;
  for (const char* must : {"Still missing", "<tracking_model>", "<task_controller>", "<tracking_controller>",
                           "The first complaint of this dialogue was"})
    EXPECT_NE(third.find(must), std::string::npos) << must;
}

// Issue 15: the transcript and the report show, per round, which findings were sent and which steps the designer
// changed. A task-model sign error passes the data-flow dialogue (it compiles) and is caught by the verifier;
// the parameter dialogue's opening sends the findings and the repairing designer's answer rewrites task_model:
// that round's record, in the transcript and in the report's "Repair rounds" table, names task_model as changed
// (by comparing step texts) after findings, with the verdict accepted. Replay reads the transcript with its
// records.
TEST(Repair, TheRoundRecordsNameTheStepTheFaultWasIn) {
  TempDir dir;
  const std::string path = dir.file("transcript.jsonl");
  SynthesisOptions o = options();
  FaultRun run;
  {
    BuiltinDesigner builtin;
    FaultyDesigner faulty(builtin, find_fault("wrong_sign_model"), 1, FaultyDesigner::Mode::kRepairing);
    ScriptedServer server = serve(faulty);
    TranscriptWriter writer(path, TranscriptWriter::Mode::kTruncate);
    LlmConfig config;
    config.base_url = server.base_url();
    config.model = "faulty-wrong_sign_model";
    config.max_attempts = 1;
    LlmClient client(config, &writer);
    o.transcript = &writer;
    run.result = synthesize(task(), task_text(), client, o);
    writer.finish();
    EXPECT_EQ(faulty.faulty_answers(), 1);
  }
  const SynthesisResult& r = run.result;
  EXPECT_EQ(r.exit_code, 0) << r.verdict << "\n" << all_problems(r);

  // The transcript: one repair-round record per answer; the repairing one follows findings and changed task_model.
  bool complete = false;
  std::vector<Json> rounds;
  const std::vector<TranscriptEntry> entries = read_transcript(path, &complete, &rounds);
  EXPECT_TRUE(complete);
  std::size_t answers = 0;
  for (const auto& d : r.dialogues) answers += d.repair_rounds.size();
  EXPECT_EQ(rounds.size(), answers);
  const Json* repairing = nullptr;
  for (const Json& j : rounds) {
    const auto changed = j.at("steps_changed").get<std::vector<std::string>>();
    if (j.at("dialogue") == "parameters" && !j.at("findings_sent").empty() &&
        std::find(changed.begin(), changed.end(), "task_model") != changed.end())
      repairing = &j;
  }
  ASSERT_NE(repairing, nullptr) << run.transcript;
  EXPECT_EQ(repairing->at("verdict").get<std::string>().rfind("accepted", 0), 0u) << repairing->dump();
  // The findings sent name what the verifier refuted (the model's sign shows in model_fidelity or stability).
  std::string sent;
  for (const auto& f : repairing->at("findings_sent")) sent += f.get<std::string>() + "\n";
  EXPECT_NE(sent.find("refuted"), std::string::npos) << sent;

  // Replay accepts the transcript with its records: every recorded answer, none of the records.
  const ReplaySource replay(path);
  std::size_t ok = 0;
  for (const TranscriptEntry& e : entries) ok += e.ok ? 1 : 0;
  EXPECT_EQ(replay.size(), ok);

  // The report's table has the same row.
  reports::write_synthesis_report(dir.str(), make_report(task(), r, o));
  const std::string md = read_text_file(dir.file("report.md"));
  const std::size_t table = md.find("## Repair rounds");
  ASSERT_NE(table, std::string::npos);
  const std::string section = md.substr(table, md.find("## Dialogues") - table);
  bool row = false;
  std::istringstream lines(section);
  for (std::string line; std::getline(lines, line);)
    row = row || (line.rfind("| parameters |", 0) == 0 && line.find("| task_model") != std::string::npos &&
                  line.find("| accepted") != std::string::npos && line.find("refuted") != std::string::npos);
  EXPECT_TRUE(row) << section;
  EXPECT_NE(read_text_file(dir.file("report.html")).find("Repair rounds"), std::string::npos);
}

class FaultKinds : public ::testing::TestWithParam<std::string> {};

TEST_P(FaultKinds, TheRepairingDesignerEndsCertifiedAndSucceeded) {
  const FaultRun run = run_with_fault(GetParam(), FaultyDesigner::Mode::kRepairing, options());
  const SynthesisResult& r = run.result;
  std::cout << GetParam() << " (repairing): " << r.verdict << "\n";
  EXPECT_EQ(run.faulty_answers, 1);
  EXPECT_EQ(r.exit_code, 0) << r.verdict << "\n" << all_problems(r);
  EXPECT_TRUE(r.gate_open);
  ASSERT_TRUE(r.success.has_value());
  EXPECT_EQ(r.success->status, exec::SuccessStatus::kSucceeded);
  // What was sent is recorded per round: a refused answer's problem says which steps it changed; a fault the
  // verifier caught appears in the parameter dialogue's opening findings, whose first answer rewrote the step.
  const FaultKind& kind = find_fault(GetParam());
  const std::string problems = all_problems(r);
  // (A format fault changes no step: its answer is refused before any block applies.)
  const bool refused = problems.find("Answer 1 changed") != std::string::npos &&
                       (kind.answer_level || problems.find(kind.step) != std::string::npos);
  const bool found = problems.find("Findings sent with the opening") != std::string::npos;
  EXPECT_TRUE(refused || found) << problems;
  if (!refused) {
    const auto& steps = r.dialogues.back().accepted_steps;
    EXPECT_NE(std::find(steps.begin(), steps.end(), kind.step), steps.end()) << kind.step;
  }
  // The repair-round records: the accepted answer that followed findings changed the fault's step (step texts
  // compared with the designer's previous, faulty answer).
  bool repaired = false;
  for (const auto& d : r.dialogues)
    for (const reports::RepairRound& rr : d.repair_rounds)
      repaired = repaired || (!rr.findings_sent.empty() && rr.verdict.rfind("accepted", 0) == 0 &&
                              std::find(rr.steps_changed.begin(), rr.steps_changed.end(), kind.step) !=
                                  rr.steps_changed.end());
  EXPECT_TRUE(repaired) << problems;
}

TEST_P(FaultKinds, TheStubbornDesignerNeverExecutesAndEndsWithAClearVerdict) {
  // A stubborn design never executes whatever the budgets, so they are tight here: 20 s per obligation (a correct
  // design's obligations may then be inconclusive on a loaded machine, which still must not execute) and 200 s for
  // the synthesis, by which the stubborn slow converter (each retuned design spends its budgets) ends.
  const FaultRun run = run_with_fault(GetParam(), FaultyDesigner::Mode::kStubborn, options(true, 200.0, 20.0));
  const SynthesisResult& r = run.result;
  std::cout << GetParam() << " (stubborn): " << r.verdict << "\n";
  EXPECT_GE(run.faulty_answers, 1);
  EXPECT_NE(r.exit_code, 0) << r.verdict;
  EXPECT_FALSE(r.gate_open) << r.verdict;
  EXPECT_FALSE(r.run.has_value());
  EXPECT_FALSE(r.verdict.empty());
  EXPECT_EQ(r.verdict.find("does not compile"), std::string::npos) << r.verdict;
}

// The fault families of issue 15 (each kind a full synthesis, twice); the rest of the taxonomy (issue 12) is
// measured by `mcverify bench` (tests/bench) and every kind is checked to change the design above.
std::vector<std::string> kind_names() {
  const std::vector<std::string> issue15 = {"wrong sign", "swapped state order", "rotation/translation swapped",
                                            "degrees for radians", "forbidden call", "missing format tag",
                                            "converter failing at the equilibrium", "slow converter",
                                            "malformed strategy"};
  std::vector<std::string> out;
  for (const FaultKind& k : fault_kinds())
    if (std::find(issue15.begin(), issue15.end(), k.family) != issue15.end() &&
        k.name != "mask_rotation_for_translation")
      out.push_back(k.name);
  return out;
}

INSTANTIATE_TEST_SUITE_P(Issue15, FaultKinds, ::testing::ValuesIn(kind_names()),
                         [](const ::testing::TestParamInfo<std::string>& i) { return i.param; });

}  // namespace
}  // namespace mcv::synth
