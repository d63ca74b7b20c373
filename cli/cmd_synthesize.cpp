// mcverify synthesize --task FILE --certify [--designer builtin|llm|replay:FILE] [--mode ...] [--out DIR]:
// the product's main job (synth/synthesize.h): dialogues, compilation, obligations, the gate, execution, reports.

#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

#include "cli/command.h"
#include "cli/llm_options.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "core/io.h"
#include "core/output_folder.h"
#include "exec/task_spec.h"
#include "reports/synthesis_report.h"
#include "synth/builtin_designer.h"
#include "synth/llm_client.h"
#include "synth/replay.h"
#include "synth/synthesize.h"
#include "synth/transcript.h"
#include "verify/signature.h"

namespace {

// Every file synthesize may write into --out; a previous run's file that this run does not write is removed.
const std::vector<std::string> kOutputFiles = {"design.py",      "transcript.jsonl", "certificate.json",
                                               "trajectory.csv", "report.md",        "report.html"};

std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

// Replaying the transcript that --out holds would replace the recording with the replay's own transcript.
void refuse_replay_over_recording(const mcv::synth::ReplaySource* replay, const std::string& out) {
  if (!replay) return;
  std::error_code ec;
  const std::filesystem::path recording = std::filesystem::path(out) / "transcript.jsonl";
  if (std::filesystem::equivalent(replay->path(), recording, ec))
    throw mcv::InputError("--designer replay:" + replay->path() + ": that transcript is " + recording.string() +
                          ", which this run would replace with its own; give another --out");
}

struct SynthesizeArgs {
  std::string task, designer = "builtin", mode = "full", out, prompts;
  bool certify = false, json = false;
  int threads = 0, max_reflections = 3, max_parameter_rounds = 4;
  double time_budget = mcv::synth::kDefaultTimeBudget, obligation_budget = mcv::synth::kDefaultObligationBudget;
  mcv::cli::LlmFlags llm;
  std::string llm_cache;
  std::string sign_key;
};

mcv::cli::RunFn setup_synthesize(CLI::App& sub) {
  auto a = std::make_shared<SynthesizeArgs>();
  sub.add_option("--task", a->task, "task file (tasks/NAME.yaml)")->required();
  sub.add_flag("--certify", a->certify,
               "discharge every proof obligation, gate on the certificate and execute the certified design on "
               "Simbody (without it: dialogues and compilation only; nothing is verified or executed)");
  sub.add_option("--designer", a->designer,
                 "builtin (offline rule-based designer, default), llm (OpenAI-compatible endpoint from "
                 "MCVERIFY_LLM_BASE_URL / MCVERIFY_LLM_MODEL / MCVERIFY_LLM_API_KEY or OPENAI_API_KEY, or the "
                 "--llm-* flags), or replay:FILE (re-run a transcript.jsonl offline)");
  sub.add_option("--mode", a->mode, "prompt mode of the ablation study: full (default), template, hierarchy, api");
  sub.add_option("--out", a->out, "output folder (default reports/<task name>/)");
  sub.add_option("--threads", a->threads, "worker threads of sampled obligations (0: all cores); results do not "
                                          "depend on it");
  sub.add_option("--max-reflections", a->max_reflections, "reflection rounds of the strategy and data-flow dialogues");
  sub.add_option("--max-parameter-rounds", a->max_parameter_rounds,
                 "evaluated answers of the parameter dialogue (opening and reflections)");
  sub.add_option("--time-budget", a->time_budget,
                 "wall-time budget of the whole synthesis in seconds (default " +
                     std::to_string(static_cast<int>(mcv::synth::kDefaultTimeBudget)) +
                     "; 0: none): past it the run ends inconclusive (exit 3), nothing executed");
  sub.add_option("--obligation-budget", a->obligation_budget,
                 "wall-time budget of each obligation and each simulation rollout in seconds (default " +
                     std::to_string(static_cast<int>(mcv::synth::kDefaultObligationBudget)) +
                     "; 0: none): past it the obligation is inconclusive and the designer is told the design is too "
                     "slow to check");
  sub.add_option("--prompts", a->prompts, "folder of the prompt texts (default: the installed prompts/)");
  mcv::cli::add_llm_options(sub, a->llm);
  sub.add_option("--llm-cache", a->llm_cache, "response cache folder of the LLM client (default: none)");
  sub.add_option("--sign-key", a->sign_key,
                 "Ed25519 private key file (mcverify keygen): sign certificate.json (with --certify)");
  sub.add_flag("--json", a->json, "print the outcome as JSON");
  sub.footer(std::string("Writes into --out: design.py (the design text), transcript.jsonl (every exchange with the "
                         "designer; never an API key), certificate.json (with --certify; signed with --sign-key), "
                         "trajectory.csv (when the gate opened and the design ran), report.md and report.html "
                         "(obligations, counterexamples, success checks, plots, dialogues, what was not checked). "
                         "All of them are written under temporary names and moved into --out at the end, so that an "
                         "interrupted or failed run leaves the previous outputs (a previous run's file that this run "
                         "does not write is removed); the transcript ends with an end record, without which replay "
                         "refuses it. Exit 0 only when the design is certified and its execution meets the task's "
                         "success criterion; 1 when an obligation is refuted or the execution fails, and always "
                         "without --certify (nothing was verified, so nothing is certified) and when a dialogue ends "
                         "without an accepted answer (the run stops early); 3 when an obligation is inconclusive or "
                         "the --time-budget ran out; 130 when interrupted (SIGINT, SIGTERM).\n") +
             mcv::cli::kExitCodesHelp);
  return [a]() -> int {
    using namespace mcv;
    if (a->threads < 0) throw InputError("--threads: expected a non-negative number, found " + std::to_string(a->threads));
    if (a->max_reflections < 0 || a->max_reflections > 20)
      throw InputError("--max-reflections: expected 0 to 20, found " + std::to_string(a->max_reflections));
    if (a->max_parameter_rounds < 1 || a->max_parameter_rounds > 20)
      throw InputError("--max-parameter-rounds: expected 1 to 20, found " + std::to_string(a->max_parameter_rounds));
    // The key is loaded before any dialogue, so that a bad key file fails now (exit 2) and not after the work.
    std::optional<verify::SigningKey> key;
    if (!a->sign_key.empty()) {
      if (!a->certify) throw InputError("--sign-key: needs --certify (without it no certificate is written)");
      key = verify::SigningKey::load(a->sign_key);
    }
    if (!(a->time_budget >= 0.0) || !(a->obligation_budget >= 0.0))
      throw InputError("--time-budget, --obligation-budget: expected a non-negative number of seconds");
    const exec::TaskSpec task = exec::load_task_spec(a->task);
    const std::string task_text = read_text_file(a->task);
    synth::SynthesisOptions options;
    options.mode = synth::prompt_mode_from_string(a->mode);
    options.certify = a->certify;
    options.max_reflections = a->max_reflections;
    options.max_parameter_rounds = a->max_parameter_rounds;
    options.prompts_dir = a->prompts;
    options.time_budget = a->time_budget;
    options.obligation_budget = a->obligation_budget;
    options.certify_options.threads = a->threads;
    const std::string out = a->out.empty() ? "reports/" + task.name : a->out;

    // The designer (validated before anything is written).
    std::unique_ptr<synth::ReplaySource> replay;
    std::unique_ptr<synth::BuiltinDesigner> builtin;
    synth::LlmConfig llm_config;
    if (a->designer == "builtin") {
      builtin = std::make_unique<synth::BuiltinDesigner>(a->prompts);
    } else if (a->designer.rfind("replay:", 0) == 0) {
      const std::string path = a->designer.substr(7);
      if (path.empty()) throw InputError("--designer replay:FILE: the file name is missing");
      replay = std::make_unique<synth::ReplaySource>(path);
    } else if (a->designer == "llm") {
      llm_config = cli::llm_config_from(a->llm);
      llm_config.cache_dir = a->llm_cache;
    } else {
      throw InputError("--designer: expected builtin, llm or replay:FILE, found \"" + a->designer + "\"");
    }

    refuse_replay_over_recording(replay.get(), out);
    // Everything is written into a staging folder and moved into `out` at the end: an interruption or an error
    // leaves `out` with its previous outputs (core/output_folder.h).
    OutputFolder folder(out, kOutputFiles);
    synth::TranscriptWriter transcript(folder.staged("transcript.jsonl"), synth::TranscriptWriter::Mode::kTruncate);
    std::unique_ptr<synth::LlmClient> llm;
    std::unique_ptr<synth::RecordingSource> recording;
    synth::ChatSource* source = nullptr;
    if (builtin) {
      recording = std::make_unique<synth::RecordingSource>(*builtin, transcript);
      source = recording.get();
    } else if (replay) {
      recording = std::make_unique<synth::RecordingSource>(*replay, transcript);
      source = recording.get();
    } else {
      llm = std::make_unique<synth::LlmClient>(llm_config, &transcript);
      source = llm.get();
    }
    if (isatty(STDERR_FILENO)) {
      std::cerr << "mcverify synthesize: " << task.name << " with " << source->describe() << " (mode "
                << a->mode << (a->certify ? ", certifying" : "") << ")\n";
      // One progress line, rewritten in place.
      options.progress = [](const std::string& what) { std::cerr << "\r\033[K  " << what << std::flush; };
    }

    options.transcript = &transcript;  // the repair-round records
    synth::SynthesisResult result;
    std::vector<std::string> files = {"design.py", "transcript.jsonl"};
    try {
      result = synth::synthesize(task, task_text, *source, options);
      if (options.progress) std::cerr << "\r\033[K";
      write_file_atomic(folder.staged("design.py"), result.design_text);
      if (result.certificate) {
        Json cert_json = result.certificate->to_json();
        if (key) verify::sign_certificate(cert_json, *key);
        write_file_atomic(folder.staged("certificate.json"), cert_json.dump(2) + "\n");  // as verify::write_certificate
        files.push_back("certificate.json");
      }
      if (result.run) {
        result.run->trajectory.write_csv(folder.staged("trajectory.csv"));
        files.push_back("trajectory.csv");
      }
      reports::SynthesisReport report = synth::make_report(task, result, options);
      files.push_back("report.md");
      files.push_back("report.html");
      report.files = files;
      reports::write_synthesis_report(folder.staging_dir(), report);
      check_interrupted("the writing of the outputs");
      transcript.finish();
      folder.commit(files);
    } catch (const Interrupted& e) {
      if (options.progress) std::cerr << "\r\033[K";
      throw Interrupted(std::string(e.what()) + "; nothing of this run was written (" + out +
                        "/ keeps its previous outputs, if any)");
    }

    if (a->json) {
      Json j{{"task", task.name},
             {"designer", result.designer},
             {"mode", a->mode},
             {"verdict", result.verdict},
             {"exit_code", result.exit_code},
             {"gate_open", result.gate_open},
             {"out", out},
             {"files", files},
             {"design_sha256", result.certificate ? result.certificate->design_sha256 : ""},
             {"certificate_content_sha256",
              result.certificate ? verify::certificate_content_sha256(result.certificate->to_json()) : ""},
             {"signature_key_id", key && result.certificate ? Json(key->key_id()) : Json(nullptr)}};
      Json obligations = Json::array();
      if (result.certificate)
        for (const auto& o : result.certificate->obligations)
          obligations.push_back({{"name", o.name}, {"status", verify::to_string(o.status)}, {"message", o.message}});
      j["obligations"] = obligations;
      j["designer_notes"] = result.service_notes;
      j["success"] = result.success ? result.success->to_json() : Json();
      cli::emit_json(j, "");
    } else {
      std::cout << task.name << ": designer " << result.designer << ", mode " << a->mode << "\n";
      for (const auto& d : result.dialogues)
        std::cout << "  dialogue " << d.name << ": " << d.rounds << " answer(s), accepted steps "
                  << (d.accepted_steps.empty() ? std::string("none") : [&] {
                       std::string s;
                       for (const auto& x : d.accepted_steps) s += (s.empty() ? "" : ", ") + x;
                       return s;
                     }())
                  << "\n";
      for (const auto& n : result.service_notes) std::cout << "  designer service: " << n << "\n";
      if (result.certificate)
        for (const auto& o : result.certificate->obligations)
          std::cout << "  " << o.name << ": " << verify::to_string(o.status) << ": " << o.message << "\n";
      if (key && result.certificate) std::cout << "  certificate signed by key " << key->key_id() << "\n";
      if (result.success)
        std::cout << "  execution: " << exec::to_string(result.success->status) << "\n" << result.success->summary();
      std::cout << "verdict: " << result.verdict << "\n"
                << "written to " << out << "/: " << join(files, ", ") << "\n";
    }
    return result.exit_code;
  };
}

}  // namespace

MCV_REGISTER_COMMAND("synthesize",
                     "design a controller for a task with a designer (builtin, llm, replay), certify it, and run it",
                     setup_synthesize);
