// mcverify llm-check [--llm-provider P] [--llm-* ...] [--json]: one tiny chat request with the configured
// profile, printing what was sent (never the key), what came back, and whether the LLM designer can use it.

#include <iostream>
#include <memory>

#include <fmt/format.h>

#include "cli/command.h"
#include "cli/llm_options.h"
#include "core/error.h"
#include "synth/extract.h"
#include "synth/llm_client.h"

namespace {

struct LlmCheckArgs {
  mcv::cli::LlmFlags llm;
  bool json = false;
};

// The designer answers in tagged fenced blocks; the check asks for the smallest such answer.
const std::vector<mcv::synth::Message> kCheckConversation = {
    {"system", "You are a control engineer. You answer with tagged Python code blocks."},
    {"user", "This is a connection check. Answer with exactly these three lines and nothing else:\n<task_model>\n"
             "```python\nA = [[0.0]]\n```"}};

mcv::Json attempt_json(const mcv::synth::TranscriptEntry& e) {
  return mcv::Json{{"attempt", e.attempt},          {"cached", e.cached},         {"status", e.status},
                   {"ok", e.ok},                    {"parameters", e.parameters}, {"note", e.note},
                   {"error", e.error},              {"finish_reason", e.finish_reason},
                   {"served_model", e.served_model}, {"usage", e.usage},          {"latency_ms", e.latency_ms},
                   {"response", e.response}};
}

std::string attempt_line(const mcv::synth::TranscriptEntry& e) {
  const mcv::synth::ChatUsage u = mcv::synth::usage_from_json(e.usage);
  std::string line = fmt::format("attempt {}: HTTP {} in {:.2f} s, sent {}", e.attempt, e.status, e.latency_ms / 1000.0,
                                 e.parameters.dump());
  if (!e.note.empty()) line += "\n    note: " + e.note;
  if (!e.served_model.empty()) line += "\n    model named by the server: " + e.served_model;
  if (!e.finish_reason.empty()) line += "\n    finish_reason: " + e.finish_reason;
  if (u.reports > 0)
    line += fmt::format("\n    tokens: prompt {}, completion {}{}", u.prompt_tokens, u.completion_tokens,
                        u.reasoning_reports ? fmt::format(", reasoning {}", u.reasoning_tokens) : std::string());
  if (!e.error.empty()) line += "\n    error: " + e.error;
  return line;
}

struct Verdict {
  int code = 0;
  std::string text;
};

Verdict judge(const std::string& answer) {
  const mcv::synth::Extraction ex = mcv::synth::extract_blocks(answer, {"task_model"});
  if (!ex.ok())
    return {1, "not usable: the answer carries no block the designer can extract (" + ex.complaint() +
                   "); the LLM designer needs answers in tagged fenced blocks"};
  return {0, "usable: the answer carries a <task_model> block the designer extracts"};
}

mcv::cli::RunFn setup_llm_check(CLI::App& sub) {
  auto a = std::make_shared<LlmCheckArgs>();
  mcv::cli::add_llm_options(sub, a->llm);
  sub.add_flag("--json", a->json, "print the check as JSON");
  sub.footer(std::string("Sends one tiny request (two short messages asking for a <task_model> block) with the "
                         "configuration `synthesize --designer llm` would use: the profile, URL, auth header (the key "
                         "is never shown), parameters, every attempt and what the server answered, the adjustments "
                         "the client made (a rejected parameter dropped), and the verdict. Writes no file. Exit 0 "
                         "when the answer is usable by the designer; 1 when the server answered but the answer has "
                         "no extractable block; 2 when the configuration is unusable; 4 when the request failed "
                         "(connection, HTTP error, an answer cut off by the token limit).\n") +
             mcv::cli::kExitCodesHelp);
  return [a]() -> int {
    using namespace mcv;
    const synth::LlmConfig config = cli::llm_config_from(a->llm);
    synth::LlmClient client(config);
    std::string answer, failure;
    Verdict verdict;
    try {
      answer = client.complete(kCheckConversation);
      verdict = judge(answer);
    } catch (const ServiceError& e) {
      failure = e.what();
      verdict = {static_cast<int>(ExitCode::kService), "not usable: " + failure};
    }
    const std::string auth = client.auth_header_shown();
    if (a->json) {
      Json attempts = Json::array();
      for (const auto& e : client.last_attempts()) attempts.push_back(attempt_json(e));
      cli::emit_json(Json{{"provider", config.provider},
                          {"endpoint", synth::url_without_credentials(client.endpoint())},
                          {"auth_header", auth.empty() ? Json() : Json(auth)},
                          {"messages", synth::messages_to_json(kCheckConversation)},
                          {"attempts", attempts},
                          {"adjustments", client.service_notes()},
                          {"answer", answer},
                          {"usable", verdict.code == 0},
                          {"verdict", verdict.text},
                          {"exit_code", verdict.code}},
                     "");
      return verdict.code;
    }
    std::cout << "profile: " << config.provider << " (" << config.profile().summary << ")\n"
              << "endpoint: " << synth::url_without_credentials(client.endpoint()) << "\n"
              << "auth: " << (auth.empty() ? "none (no key set)" : auth) << "\n"
              << "messages: " << kCheckConversation.size() << " (a system line and a request for a <task_model> block)\n";
    for (const auto& e : client.last_attempts()) std::cout << attempt_line(e) << "\n";
    for (const auto& n : client.service_notes()) std::cout << "designer service: " << n << "\n";
    if (failure.empty()) std::cout << "answer: " << Json(answer).dump() << "\n";
    std::cout << "verdict: " << verdict.text << "\n";
    return verdict.code;
  };
}

}  // namespace

MCV_REGISTER_COMMAND("llm-check",
                     "send one tiny request to the configured LLM server and say whether the designer can use it",
                     setup_llm_check);
