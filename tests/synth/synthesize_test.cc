// The synthesis pipeline end to end (issue 5): dialogues, compilation, certification, the gate and execution on
// the real Simbody plant, with the builtin designer, a replayed transcript, and an LLM client talking to a real
// HTTP server on 127.0.0.1. The task is tests/synth/data/balance_quick.yaml: tasks/balance.yaml with small sample
// counts (the pipeline is the same; only the sampled claims are weaker).

#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <chrono>
#include <cstdio>
#include <functional>
#include <map>
#include <string>

#include "core/io.h"
#include "exec/reference_designs.h"
#include "exec/task_spec.h"
#include "reports/synthesis_report.h"
#include "synth/builtin_designer.h"
#include "synth/extract.h"
#include "synth/llm_client.h"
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

std::string full(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

const exec::TaskSpec& task() { return testing::quick_task(); }
const std::string& task_text() { return testing::quick_task_text(); }

SynthesisOptions quick_options() {
  SynthesisOptions o;
  o.certify_options.threads = 1;
  return o;
}

double final_pole_angle(const exec::RunResult& run) {
  const auto& names = run.trajectory.joint_names;
  const auto it = std::find(names.begin(), names.end(), "PolePin");
  EXPECT_NE(it, names.end());
  return run.trajectory.samples.back().q[it - names.begin()];
}

void expect_certified_and_successful(const SynthesisResult& r) {
  EXPECT_EQ(r.exit_code, 0) << r.verdict;
  EXPECT_TRUE(r.gate_open) << r.verdict;
  ASSERT_TRUE(r.certificate.has_value());
  EXPECT_EQ(r.certificate->status(), verify::ObligationStatus::kCertified);
  ASSERT_TRUE(r.certificate_check.has_value());
  EXPECT_TRUE(r.certificate_check->ok());
  std::vector<std::string> names;
  for (const auto& o : r.certificate->obligations) {
    names.push_back(o.name);
    EXPECT_EQ(o.status, verify::ObligationStatus::kCertified) << o.name << ": " << o.message;
  }
  // Every obligation LQRController + linear model + PoseForceController bring, the baseline ones and the balance
  // kind's actuator_limits.
  EXPECT_EQ(names, (std::vector<std::string>{"interface", "riccati", "model_stability", "plant_stability",
                                             "model_fidelity", "task_convergence", "task_success",
                                             "actuator_limits"}));
  ASSERT_TRUE(r.run.has_value());
  EXPECT_EQ(r.run->status, exec::RunStatus::kCompleted);
  ASSERT_TRUE(r.success.has_value());
  EXPECT_EQ(r.success->status, exec::SuccessStatus::kSucceeded) << r.success->summary();
  // The pole is held upright from 0.1 rad: within the task's tolerance at the end of the 10 s run.
  EXPECT_LT(std::abs(final_pole_angle(*r.run)), task().balance.angle_tolerance);
  // The certificate checks independently from its JSON and the texts it hashes, and the gate re-derives it.
  const verify::CertificateCheck again =
      verify::check_certificate(r.certificate->to_json(), "certificate", r.design_text, task_text());
  EXPECT_TRUE(again.ok());
  ASSERT_TRUE(r.gate_report.has_value());
  EXPECT_TRUE(r.gate_report->ok());
}

TEST(Synthesize, BuiltinDesignerBalancesThePoleOffline) {
  BuiltinDesigner designer;
  const SynthesisResult r = synthesize(task(), task_text(), designer, quick_options());
  expect_certified_and_successful(r);
  EXPECT_EQ(r.designer.rfind("builtin:", 0), 0u) << r.designer;
  EXPECT_NE(r.certificate->designer.find("builtin"), std::string::npos);
  ASSERT_EQ(r.dialogues.size(), 3u);
  EXPECT_EQ(r.dialogues[0].name, "strategy");
  EXPECT_EQ(r.dialogues[1].name, "data_flow");
  EXPECT_EQ(r.dialogues[2].name, "parameters");
  // The designer is told the scene in words and asks the arm's inertia by a template query (issue 15): its cart
  // mass is the cart's 0.1 kg plus the arm's inertia along y, read from the prompt's 4 significant digits.
  const exec::BalanceDesign reference = exec::make_balance_design(task());
  EXPECT_NEAR(designer.effective_cart_mass(), reference.effective_cart_mass, 1e-3 * reference.effective_cart_mass);
  EXPECT_NE(r.design_text.find("M = 0.1 + arm_inertia_along([0, 1, 0])"), std::string::npos) << r.design_text;
  EXPECT_NE(r.design_text.find("LQRController"), std::string::npos);
  EXPECT_NE(r.design_text.find("PoseForceController"), std::string::npos);

  // The semistability claim is re-verified from the stored matrices: a forged transversal radius or a dropped
  // neutral mode is caught.
  auto tampered_check = [&](const std::function<void(Json&)>& edit) {
    Json cert = r.certificate->to_json();
    for (Json& o : cert["obligations"])
      if (o["name"] == "plant_stability") edit(o["evidence"]);
    std::string all;
    for (const std::string& m : verify::check_certificate(cert, "tampered", r.design_text, task_text()).mismatches)
      all += m + "\n";
    return all;
  };
  EXPECT_NE(tampered_check([](Json& ev) { ev["transversal_spectral_radius"] = 0.5; })
                .find("transversal spectral radius"),
            std::string::npos);
  EXPECT_NE(tampered_check([](Json& ev) { ev["neutral_modes"] = Json::array(); }).find("0 neutral modes stored"),
            std::string::npos);

  // The report names the designer, every obligation and the verdict.
  const reports::SynthesisReport report = make_report(task(), r, quick_options());
  const std::string md = reports::render_markdown(report);
  EXPECT_NE(md.find("builtin"), std::string::npos);
  EXPECT_NE(md.find("task_convergence"), std::string::npos);
  EXPECT_NE(md.find("certified and succeeded"), std::string::npos);
  EXPECT_FALSE(report.eigenvalues.empty());
  EXPECT_FALSE(report.sampled.empty());
  EXPECT_FALSE(report.checks_not_run.empty());
  // Plots carry the design's declared names with units, the pole band and settle time, the sample count drawn and
  // task_convergence's own quantity; the plant spectrum's neutral mode is marked; every generalisation range is
  // stated as not exercised; every registered obligation ran, so none is listed as not run.
  auto plot_titled = [&](const std::vector<reports::TimeSeriesPlot>& plots, const std::string& part) {
    return std::find_if(plots.begin(), plots.end(), [&](const auto& p) { return p.title.find(part) != std::string::npos; });
  };
  const auto state = plot_titled(report.plots, "task state");
  ASSERT_NE(state, report.plots.end());
  EXPECT_EQ(state->series.at(1).label, "theta (rad)");
  const auto pole = plot_titled(report.plots, "pole angle");
  ASSERT_NE(pole, report.plots.end());
  ASSERT_EQ(pole->reference_lines.size(), 2u);
  EXPECT_EQ(pole->vertical_lines.size(), 1u);
  const auto ratio = plot_titled(report.sampled, "V(z(t)) / V(z(0))");
  ASSERT_NE(ratio, report.sampled.end());
  EXPECT_TRUE(ratio->log_y);
  EXPECT_NE(ratio->legend_note.find(" samples drawn"), std::string::npos);
  ASSERT_EQ(report.eigenvalues.size(), 2u);
  EXPECT_EQ(report.eigenvalues[1].neutral.size(), 1u);  // the arm's manifold of equilibria (semistable)
  EXPECT_EQ(report.generalisation.size(), task().generalisation.size());
  for (const auto& g : report.generalisation) EXPECT_FALSE(g.exercised) << g.name;
  // Every registered obligation ran but those no template of this design and not the task's kind brings
  // (impedance_passivity comes with CartesianStiffnessController, safety_feasibility and safety_invariance with
  // SafeController, collision_free with the pick_and_place kind), each listed with why; the balance kind brings
  // actuator_limits, which ran.
  ASSERT_EQ(report.obligations_not_run.size(), 4u);
  for (const auto& n : report.obligations_not_run) {
    EXPECT_NE(n.name, "actuator_limits");
    if (n.name == "impedance_passivity") {
      EXPECT_NE(n.reason.find("CartesianStiffnessController"), std::string::npos) << n.reason;
    } else if (n.name == "safety_feasibility" || n.name == "safety_invariance") {
      EXPECT_NE(n.reason.find("SafeController"), std::string::npos) << n.reason;
    } else {
      EXPECT_EQ(n.name, "collision_free");
      EXPECT_NE(n.reason.find("this task is of kind balance"), std::string::npos) << n.reason;
    }
  }
  bool limits = false;
  for (const verify::Obligation& o : r.certificate->obligations)
    limits = limits || (o.name == "actuator_limits" && o.status == verify::ObligationStatus::kCertified);
  EXPECT_TRUE(limits);
  EXPECT_TRUE(r.certificate->to_json()["extra"]["obligations_not_required"].is_array());
}

TEST(Synthesize, ReplayOfATranscriptGivesTheIdenticalDesignAndCertificate) {
  TempDir dir;
  const std::string path = dir.file("transcript.jsonl");
  SynthesisResult recorded;
  {
    BuiltinDesigner designer;
    TranscriptWriter writer(path, TranscriptWriter::Mode::kTruncate);
    RecordingSource source(designer, writer);
    recorded = synthesize(task(), task_text(), source, quick_options());
    writer.finish();
  }
  std::string design[2], hash[2];
  for (int k = 0; k < 2; ++k) {
    ReplaySource replay(path);
    const SynthesisResult r = synthesize(task(), task_text(), replay, quick_options());
    EXPECT_TRUE(replay.exhausted()) << "replay " << k << " used " << replay.consumed() << " of " << replay.size();
    ASSERT_TRUE(r.certificate.has_value());
    design[k] = r.design_text;
    hash[k] = verify::certificate_content_sha256(r.certificate->to_json());
    EXPECT_EQ(r.exit_code, recorded.exit_code);
    EXPECT_EQ(r.certificate->design_sha256, recorded.certificate->design_sha256);
    // Apart from the designer's name, the obligations are those of the recorded run, evidence included.
    ASSERT_EQ(r.certificate->obligations.size(), recorded.certificate->obligations.size());
    for (std::size_t i = 0; i < r.certificate->obligations.size(); ++i) {
      Json a = r.certificate->obligations[i].to_json(), b = recorded.certificate->obligations[i].to_json();
      a.erase("seconds");
      b.erase("seconds");
      EXPECT_EQ(a, b) << r.certificate->obligations[i].name;
    }
  }
  EXPECT_EQ(design[0], recorded.design_text);
  EXPECT_EQ(design[0], design[1]);
  EXPECT_EQ(hash[0], hash[1]);
}

TEST(Synthesize, ReplayThatDivergesSaysWhere) {
  TempDir dir;
  const std::string path = dir.file("transcript.jsonl");
  {
    BuiltinDesigner designer;
    TranscriptWriter writer(path, TranscriptWriter::Mode::kTruncate);
    RecordingSource source(designer, writer);
    synthesize(task(), task_text(), source, quick_options());
    writer.finish();
  }
  // The same transcript against another task description: the first request already differs.
  exec::TaskSpec other = task();
  other.description += " Keep it gentle.";
  ReplaySource replay(path);
  testing::expect_throw_containing<ServiceError>([&] { synthesize(other, task_text(), replay, quick_options()); },
                                                 {"diverges", "exchange 1"});
}

// The design blocks an LLM might write, with the task model's A as a parameter.
testing::Reply ok_reply(const std::string& content) {
  testing::Reply r;
  r.body = testing::completion_body(content);
  return r;
}

std::string strategy_answer(const std::string& theta_row) {
  const double M = exec::make_balance_design(task()).effective_cart_mass;
  return "The pole is an inverted pendulum on the cart; I use LQR on the linearized cart-pole and a pose/force "
         "controller along y.\n\n<task_model>\n```python\nimport numpy as np\nM = " +
         full(M) +
         "\nm = 0.01\nl = 0.25\ng = 9.81\n"
         "A = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [0, m * g / M, 0, 0], " +
         theta_row +
         "])\n"
         "B = np.array([[0], [0], [1 / M], [1 / (M * l)]])\n"
         "task_model = setup_linear_model(np.zeros(4), np.zeros(1), A, B)\n```\n\n"
         "<tracking_model>\n```python\ntracking_model = setup_arm_with_objects_model(arm_type, object_info)\n```\n\n"
         "<task_controller>\n```python\nQ = np.diag([2000.0, 100.0, 10.0, 1.0])\nR = np.array([[1.0]])\n"
         "task_controller = LQRController(task_model, Q, R)\n```\n\n"
         "<tracking_controller>\n```python\n"
         "tracking_controller = PoseForceController(tracking_model, force_control_axis_mask=[0, 0, 0, 0, 1, 0],\n"
         "                                          velocity_weighted_redundancy=1)\n```\n";
}

const char* kDataFlowAnswer =
    "Converters:\n\n<task_converter>\n```python\nimport numpy as np\n"
    "def x(measured_ee_pose, measured_ee_twist, measured_joint_states, controller_parameters):\n"
    "    y0 = controller_parameters[\"initial_ee_pose\"][4]\n"
    "    pole = measured_joint_states[\"PolePin\"]\n"
    "    return np.array([measured_ee_pose[4] - y0, pole[\"positions\"][0], measured_ee_twist[4], "
    "pole[\"velocities\"][0]])\n```\n\n"
    "<tracking_converter>\n```python\nimport numpy as np\n"
    "def target_pose(controller_parameters):\n    return controller_parameters[\"initial_ee_pose\"]\n\n"
    "def wrench(task_u):\n    w = np.zeros(6)\n    w[4] = task_u[0]\n    return w\n```\n";

const char* kMetricsAnswer =
    "I will watch the pole angle.\n\n<metrics>\n```python\n"
    "def pole_angle(measured_joint_states):\n    return measured_joint_states[\"PolePin\"][\"positions\"][0]\n```\n";

TEST(Synthesize, SignErrorInTheTaskModelIsRefutedAndTheCounterexampleLeadsToACertifiedDesign) {
  // The gravity term of theta'' written with the wrong sign: a hanging pendulum instead of an inverted one.
  const std::string wrong = "[0, -(M + m) * g / (M * l), 0, 0]";
  const std::string right = "[0, (M + m) * g / (M * l), 0, 0]";
  const std::string fix_answer =
      "The verifier's model_fidelity counterexample shows the plant's pole falling where my model predicts it "
      "returning: the gravity term of theta'' must be positive for an inverted pendulum.\n\n" +
      strategy_answer(right).substr(strategy_answer(right).find("<task_model>"),
                                    strategy_answer(right).find("<tracking_model>") -
                                        strategy_answer(right).find("<task_model>"));
  ScriptedServer server({ok_reply(strategy_answer(wrong)),
                         ok_reply("Strategy: LQR on the cart-pole, pose/force control along y."),
                         ok_reply(kDataFlowAnswer),
                         ok_reply("Converters: task state from the pose, wrench along y."),
                         ok_reply(kMetricsAnswer),
                         ok_reply(fix_answer),
                         ok_reply("Fixed the sign of the gravity term; certified.")});
  TempDir dir;
  TranscriptWriter writer(dir.file("transcript.jsonl"), TranscriptWriter::Mode::kTruncate);
  LlmConfig config;
  config.base_url = server.base_url();
  config.model = "scripted-model";
  config.max_attempts = 1;
  LlmClient client(config, &writer);
  const SynthesisResult r = synthesize(task(), task_text(), client, quick_options());

  ASSERT_EQ(server.requests(), 7);
  // The parameter dialogue opened with the refutation and needed the reflection turn.
  ASSERT_EQ(r.dialogues.size(), 3u);
  const reports::DialogueRecord& params = r.dialogues[2];
  EXPECT_EQ(params.rounds, 2);
  ASSERT_EQ(params.problems.size(), 2u);  // the opening's findings, then answer 1's
  EXPECT_NE(params.problems[0].find("Findings sent with the opening"), std::string::npos) << params.problems[0];
  EXPECT_NE(params.problems[1].find("refuted"), std::string::npos) << params.problems[1];
  // The reflection turn (request 6) carried the verifier's counterexample back to the designer.
  const std::string reflection = server.received()[5].body;
  EXPECT_NE(reflection.find("model_fidelity: refuted"), std::string::npos);
  EXPECT_NE(reflection.find("counterexample: initial state"), std::string::npos);
  // ... and the corrected model is certified and balances the pole.
  expect_certified_and_successful(r);
  EXPECT_NE(r.design_text.find(right), std::string::npos);
  EXPECT_EQ(r.design_text.find(wrong), std::string::npos);
  EXPECT_EQ(r.designer.rfind("llm: model scripted-model", 0), 0u) << r.designer;
}

// --- the LLM designer against servers that behave like each provider (issue 16) --------------------------------

const std::string kProviderKey = "sk-provider-SECRET-42";

SynthesisOptions without_certify() {
  SynthesisOptions o = quick_options();
  o.certify = false;
  return o;
}

// The six answers of a correct design (strategy, summary, data flow, summary, metrics, summary) as `model` would
// send them, each with `usage`.
std::vector<testing::Reply> design_script(const std::string& model, const std::string& usage) {
  std::vector<testing::Reply> out;
  for (const std::string& content :
       {strategy_answer("[0, (M + m) * g / (M * l), 0, 0]"), std::string("Strategy: LQR, pose/force along y."),
        std::string(kDataFlowAnswer), std::string("Converters written."), std::string(kMetricsAnswer),
        std::string("Pole angle watched; nothing to retune.")}) {
    testing::Reply r;
    r.body = testing::completion_body(content, "stop", model, usage);
    out.push_back(r);
  }
  return out;
}

void expect_no_provider_key(const std::string& path) {
  EXPECT_EQ(read_text_file(path).find(kProviderKey), std::string::npos) << "the API key leaked into " << path;
}

TEST(Synthesize, TodaysRequestAgainstAReasoningModelCompletesAndTheReportSaysWhatChanged) {
  // The generic profile sends temperature 0 and max_tokens: a reasoning model rejects both (OpenAI's bodies), the
  // client adjusts once, and the synthesis completes, with the report saying it was not at temperature 0. (The
  // certification does not depend on the server; SignErrorInTheTaskModel... certifies an LLM's design.)
  const std::string usage = R"({"prompt_tokens": 1000, "completion_tokens": 600,
                                "completion_tokens_details": {"reasoning_tokens": 400}})";
  ScriptedServer server(design_script("o3-2025-04-16", usage), testing::openai_reasoning_gate(kProviderKey));
  TempDir dir;
  const std::string path = dir.file("transcript.jsonl");
  SynthesisResult r;
  {
    TranscriptWriter writer(path, TranscriptWriter::Mode::kTruncate);
    LlmConfig config;
    config.base_url = server.base_url();
    config.model = "o3";
    config.api_key = kProviderKey;
    config.max_tokens = 8000;
    config.max_attempts = 1;
    LlmClient client(config, &writer);
    r = synthesize(task(), task_text(), client, without_certify());
    writer.finish();  // a finished run's transcript ends with its end record (replay requires it)
  }
  EXPECT_EQ(server.requests(), 8) << "two rejections, then the six answers";
  ASSERT_EQ(r.dialogues.size(), 3u);
  for (const auto& d : r.dialogues) EXPECT_TRUE(d.problems.empty()) << d.name << ": " << d.problems.at(0);
  ASSERT_EQ(r.service_notes.size(), 3u);
  EXPECT_NE(r.service_notes[1].find("not at the requested 0.0"), std::string::npos) << r.service_notes[1];

  // Tokens and time per dialogue, and the notes, in the report.
  ASSERT_EQ(r.dialogues.size(), 3u);
  EXPECT_EQ(r.dialogues[0].cost.requests, 2);
  EXPECT_TRUE(r.dialogues[0].cost.tokens_reported);
  EXPECT_EQ(r.dialogues[0].cost.prompt_tokens, 2000);
  EXPECT_EQ(r.dialogues[0].cost.reasoning_tokens, 800);
  EXPECT_GT(r.dialogues[0].cost.seconds, 0.0);
  const std::string md = reports::render_markdown(make_report(task(), r, without_certify()));
  EXPECT_NE(md.find("| total | 6 |"), std::string::npos) << md.substr(md.find("## Dialogues"), 1200);
  EXPECT_NE(md.find("| 6000 | 3600 | 2400 |"), std::string::npos) << md.substr(md.find("## Dialogues"), 1200);
  EXPECT_NE(md.find("not at the requested 0.0"), std::string::npos);
  EXPECT_NE(md.find("o3-2025-04-16"), std::string::npos);
  expect_no_provider_key(path);

  // The transcript replays (the rejected attempts are skipped) to the same design.
  ReplaySource replay(path);
  EXPECT_EQ(synthesize(task(), task_text(), replay, without_certify()).design_text, r.design_text);
  EXPECT_TRUE(replay.exhausted());
}

// A server like each provider, and what the client must send it.
struct ProviderServer {
  std::string provider;
  testing::Gate gate;
  std::string route = "/v1/chat/completions";
  std::vector<testing::Reply> before;  // replies before the answers (rate limits, a loading model)
  std::string model = "served-model";  // the model the server names
  std::string usage = R"({"prompt_tokens": 100, "completion_tokens": 50})";
  bool with_key = false;
};

std::vector<ProviderServer> provider_servers() {
  const auto azure_429 = [] {
    testing::Reply r;
    r.status = 429;
    r.body = R"({"error": {"code": "429", "message": "Requests to the ChatCompletions_Create Operation under Azure )"
             R"(OpenAI API version 2024-10-21 have exceeded token rate limit. Please retry after 1 second."}})";
    r.headers = {{"Retry-After", "1"}, {"retry-after-ms", "10"}};
    return r;
  };
  const auto loading = [] {
    testing::Reply r;
    r.status = 503;
    r.body = R"({"error": {"code": 503, "message": "Loading model", "type": "unavailable_error"}})";
    r.headers = {{"Retry-After", "0"}};
    return r;
  };
  const std::string reasoning_usage =
      R"({"prompt_tokens": 900, "completion_tokens": 500, "completion_tokens_details": {"reasoning_tokens": 300}})";
  return {
      {"openai", testing::openai_reasoning_gate(kProviderKey), "/v1/chat/completions", {}, "gpt-5-2025-08-07",
       reasoning_usage, true},
      {"azure", testing::azure_gate(kProviderKey, "2024-10-21"), "/openai/deployments/mcv-o3/chat/completions",
       {azure_429()}, "o3-2025-04-16", reasoning_usage, true},
      {"ollama", testing::keyless_gate(), "/v1/chat/completions", {}, "llama3.2:latest"},
      {"vllm", testing::keyless_gate(), "/v1/chat/completions", {}, "Qwen/Qwen2.5-7B-Instruct"},
      {"llamacpp", testing::keyless_gate(), "/v1/chat/completions", {loading()}, "qwen2.5-7b-instruct-q4_k_m.gguf"},
  };
}

TEST(Synthesize, CompletesAgainstEveryProviderProfile) {
  const SynthesisOptions o = without_certify();  // the dialogues and the design: what depends on the server
  for (const ProviderServer& p : provider_servers()) {
    SCOPED_TRACE(p.provider);
    std::vector<testing::Reply> script = p.before;
    for (const testing::Reply& r : design_script(p.model, p.usage)) script.push_back(r);
    ScriptedServer server(script, p.gate, p.route);
    TempDir dir;
    const std::string path = dir.file(p.provider + ".jsonl");
    TranscriptWriter writer(path, TranscriptWriter::Mode::kTruncate);
    // As the command line builds it: the profile from the environment, the key only where the profile takes one.
    const std::map<std::string, std::string> env = {{"MCVERIFY_LLM_PROVIDER", p.provider},
                                                    {"OPENAI_API_KEY", kProviderKey},
                                                    {"AZURE_OPENAI_API_KEY", kProviderKey}};
    LlmConfig config = LlmConfig::from_environment([&env](const char* name) -> const char* {
      const auto it = env.find(name);
      return it == env.end() ? nullptr : it->second.c_str();
    });
    EXPECT_EQ(config.api_key.empty(), !p.with_key);
    config.base_url = p.provider == "azure" ? server.root_url() : server.base_url();
    config.model = p.provider == "azure" ? "mcv-o3" : "requested-model";
    config.max_tokens = 4000;
    config.initial_backoff = std::chrono::milliseconds(1);
    LlmClient client(config, &writer);
    const SynthesisResult r = synthesize(task(), task_text(), client, o);

    EXPECT_EQ(server.requests(), static_cast<int>(script.size()));
    ASSERT_EQ(r.dialogues.size(), 3u);
    for (const auto& d : r.dialogues) {
      EXPECT_TRUE(d.problems.empty()) << d.name << ": " << (d.problems.empty() ? "" : d.problems[0]);
      EXPECT_TRUE(d.cost.tokens_reported) << d.name;
    }
    EXPECT_NE(r.design_text.find("[0, (M + m) * g / (M * l), 0, 0]"), std::string::npos);
    EXPECT_NE(r.designer.find("(provider " + p.provider + ")"), std::string::npos) << r.designer;
    ASSERT_FALSE(r.service_notes.empty());
    EXPECT_NE(r.service_notes[0].find(p.model), std::string::npos) << r.service_notes[0];
    // Every answer's model, usage and finish reason are in the transcript; the key is not.
    for (const TranscriptEntry& e : read_transcript(path)) {
      if (!e.ok) continue;
      EXPECT_EQ(e.served_model, p.model);
      EXPECT_EQ(e.finish_reason, "stop");
      EXPECT_TRUE(e.usage.is_object());
      EXPECT_EQ(e.parameters.contains("temperature"), p.provider != "openai" && p.provider != "azure");
      EXPECT_EQ(e.parameters.contains("max_completion_tokens"), p.provider == "openai" || p.provider == "azure");
    }
    expect_no_provider_key(path);
  }
}

TEST(Synthesize, WithoutCertifyNothingIsVerifiedOrExecuted) {
  BuiltinDesigner designer;
  SynthesisOptions o = quick_options();
  o.certify = false;
  const SynthesisResult r = synthesize(task(), task_text(), designer, o);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_FALSE(r.gate_open);
  EXPECT_FALSE(r.certificate.has_value());
  EXPECT_FALSE(r.run.has_value());
  EXPECT_NE(r.verdict.find("--certify"), std::string::npos);
}

TEST(Synthesize, DesignerThatNeverAnswersInFormatKeepsTheBlankDesignAndTheGateClosed) {
  std::vector<testing::Reply> script(40, ok_reply("I am not sure what to do here."));
  ScriptedServer server(script);
  LlmConfig config;
  config.base_url = server.base_url();
  config.model = "confused-model";
  config.max_attempts = 1;
  LlmClient client(config);
  SynthesisOptions o = quick_options();
  o.max_reflections = 1;
  o.max_parameter_rounds = 1;
  const SynthesisResult r = synthesize(task(), task_text(), client, o);
  // The blank design (zero torques) is what remains, and the run stops after the strategy dialogue (issue 15):
  // no request is spent on the blank design, nothing is verified, nothing runs.
  EXPECT_EQ(r.design_text, Design::blank().canonical_text());
  EXPECT_FALSE(r.gate_open);
  EXPECT_FALSE(r.run.has_value());
  EXPECT_FALSE(r.certificate.has_value());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.verdict.find("stopped early"), std::string::npos) << r.verdict;
  EXPECT_EQ(server.requests(), 2);  // two strategy answers, no summary
  ASSERT_EQ(r.dialogues.size(), 1u);
  EXPECT_NE(r.dialogues[0].problems.at(0).find("no block for step \"task_model\""), std::string::npos);
}

TEST(BuiltinDesigner, RetunesFromTheFailedChecksAndFindingsItIsShown) {
  BuiltinDesigner designer;
  const std::string scene = task_in_words(task(), make_compile_context(task()));
  const std::vector<Message> conversation = {
      {"system", "... Prompt mode: full ..."},
      {"user", "# Dialogue 3 of 3: parameters\n" + scene + "...\nSuccess criterion (balance): failed\n"
               "- ee_y_travel: FAILED (value 0.09, threshold 0.08): max |y - y0|, m\n"
               "- pole_settled: passed (value 1.2, threshold 3): s\n"
               "- plant_stability: refuted: the one-period map has spectral radius 1.01\n"}};
  const std::string answer = designer.complete(conversation);
  BuiltinDesigner fresh;
  fresh.complete({conversation[0], {"user", "# Dialogue 3 of 3: parameters\n" + scene}});
  const BuiltinDesigner::Weights w0 = fresh.weights();
  // Bryson's rule from the prompt's words: a quarter of the 8 cm travel, the 0.1 rad initial tilt.
  EXPECT_NEAR(w0.q[0], 1.0 / (0.02 * 0.02), 1e-9);
  EXPECT_NEAR(w0.q[1], 1.0 / (0.1 * 0.1), 1e-9);
  const Extraction ex = extract_blocks(answer, {"metrics", "task_model", "task_controller", "tracking_controller"}, false);
  ASSERT_TRUE(ex.ok()) << ex.complaint();
  EXPECT_TRUE(ex.blocks.count("metrics"));
  ASSERT_TRUE(ex.blocks.count("task_controller"));
  const BuiltinDesigner::Weights& w = designer.weights();
  EXPECT_DOUBLE_EQ(w.q[0], 4.0 * w0.q[0]);  // the cart travelled too far
  EXPECT_DOUBLE_EQ(w.q[1], w0.q[1]);        // the pole settled: unchanged
  EXPECT_DOUBLE_EQ(w.r, 4.0 * w0.r);        // a refuted plant stability: gentler pushes
  EXPECT_NE(ex.blocks.at("task_controller").code.find("np.diag([10000, 100,"), std::string::npos)
      << ex.blocks.at("task_controller").code;
  // With nothing failing it keeps the gains and names the metrics only.
  const std::string keep = designer.complete({{"system", "Prompt mode: full"},
                                              {"user", "# Dialogue 3 of 3: parameters\n" + scene +
                                                           "- ee_y_travel: passed\n"}});
  const Extraction kept = extract_blocks(keep, {"metrics", "task_model", "task_controller", "tracking_controller"}, false);
  ASSERT_TRUE(kept.ok()) << kept.complaint();
  EXPECT_EQ(kept.blocks.size(), 1u);
  EXPECT_TRUE(kept.blocks.count("metrics"));
}

// Prompt modes of the ablation study, with the builtin designer answering within each mode's limits.
TEST(Synthesize, TemplateModeHasNoTaskLevelAndCertifiesWhatItRuns) {
  BuiltinDesigner designer;
  SynthesisOptions o = quick_options();
  o.mode = PromptMode::kTemplate;
  const SynthesisResult r = synthesize(task(), task_text(), designer, o);
  EXPECT_EQ(r.exit_code, 0) << r.verdict;
  ASSERT_TRUE(r.certificate.has_value());
  std::vector<std::string> names;
  for (const auto& ob : r.certificate->obligations) names.push_back(ob.name);
  // No task model or task controller: only what every task, the balance kind and the tracking template bring.
  EXPECT_EQ(names, (std::vector<std::string>{"interface", "plant_stability", "task_success", "actuator_limits"}));
  EXPECT_NE(r.design_text.find("task_controller = None"), std::string::npos);
  EXPECT_EQ(r.design_text.find("LQRController"), std::string::npos);
  EXPECT_EQ(r.dialogues.at(0).accepted_steps, (std::vector<std::string>{"tracking_controller", "tracking_model"}));
  ASSERT_TRUE(r.success.has_value());
  EXPECT_EQ(r.success->status, exec::SuccessStatus::kSucceeded);
}

// The api and hierarchy modes (no templates, no robot model in the code): the builtin designer writes a
// joint-space balancing law from the conversation alone (synth/builtin_designer.h). It balances the pole and
// learns the gravity torque from the joint offsets over the parameter rounds (without actuator_limits its
// design was certified and succeeded: session 6), but its torques c F drive the light wrist joints directly, and
// the catch takes Actuator5 past its velocity limit (measured 1.15 of 1.2218 rad/s at t = 0.156 s from the task's
// start, with the joint path d weighted by the stated limits; softer LQR weights barely change it). The balance
// kind brings actuator_limits, so the gate refuses it and nothing executes: the known limit of these modes'
// law, until it is velocity-aware as the pose/force controller now is.
class JointLawModes : public ::testing::TestWithParam<PromptMode> {};

TEST_P(JointLawModes, TheJointSpaceLawExceedsTheWristsVelocityLimitAndNothingExecutes) {
  BuiltinDesigner designer;
  SynthesisOptions o = quick_options();
  o.mode = GetParam();
  const SynthesisResult r = synthesize(task(), task_text(), designer, o);
  EXPECT_EQ(r.exit_code, 1) << r.verdict;
  EXPECT_FALSE(r.gate_open) << r.verdict;
  EXPECT_FALSE(r.run.has_value());
  ASSERT_TRUE(r.certificate.has_value());
  std::vector<std::string> names;
  const verify::Obligation* limits = nullptr;
  for (const auto& ob : r.certificate->obligations) {
    names.push_back(ob.name);
    if (ob.name == "actuator_limits") limits = &ob;
  }
  // No task model or controller template: only what every task, the balance kind and the identity tracking
  // controller bring.
  EXPECT_EQ(names, (std::vector<std::string>{"interface", "plant_stability", "task_success", "actuator_limits"}));
  ASSERT_NE(limits, nullptr);
  EXPECT_EQ(limits->status, verify::ObligationStatus::kRefuted) << limits->message;
  EXPECT_NE(limits->message.find("Actuator5"), std::string::npos) << limits->message;
  ASSERT_EQ(r.dialogues.size(), 2u);  // no strategy dialogue: the controller is fixed
  EXPECT_EQ(r.dialogues[0].name, "data_flow");
  EXPECT_NE(r.design_text.find("IdentityController"), std::string::npos);
  EXPECT_EQ(r.design_text.find("LQRController"), std::string::npos);
  if (GetParam() == PromptMode::kHierarchy) {
    EXPECT_NE(r.design_text.find("# Level 1, task space"), std::string::npos);
  }
  // The joint path is weighted by the velocity limits the opening states.
  EXPECT_NE(r.design_text.find("W^-1 = diag(velocity"), std::string::npos);
  // The rounds: the data-flow design sags (ee_z among the findings sent to the first parameter answer, which
  // adds the metrics), and later answers learn the gravity torque from the joint offsets.
  const auto& rounds = r.dialogues[1].repair_rounds;
  ASSERT_GE(rounds.size(), 2u);
  bool sag = false;
  for (const std::string& f : rounds[0].findings_sent) sag = sag || f.rfind("ee_z FAILED", 0) == 0;
  EXPECT_TRUE(sag);
  EXPECT_EQ(rounds[0].steps_changed, std::vector<std::string>{"metrics"});
  EXPECT_EQ(rounds[1].steps_changed, std::vector<std::string>{"tracking_converter"});  // the learned gravity
  EXPECT_EQ(rounds.back().verdict.rfind("not accepted", 0), 0u) << rounds.back().verdict;
}

INSTANTIATE_TEST_SUITE_P(ApiHierarchy, JointLawModes, ::testing::Values(PromptMode::kApi, PromptMode::kHierarchy),
                         [](const ::testing::TestParamInfo<PromptMode>& i) { return std::string(to_string(i.param)); });

}  // namespace
}  // namespace mcv::synth
