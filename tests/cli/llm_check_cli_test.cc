// `mcverify llm-check` as a user runs it, against real HTTP servers on 127.0.0.1 that behave like the providers:
// what was sent (never the key), what came back, the verdict and the documented exit codes.

#include <gtest/gtest.h>
#include <stdlib.h>

#include <string>

#include <nlohmann/json.hpp>

#include "cli_runner.h"
#include "test_servers.h"

namespace mcv::cli_test {
namespace {

using synth::testing::completion_body;
using synth::testing::Reply;
using synth::testing::ScriptedServer;

const std::string kKey = "sk-check-SECRET-0042";
const std::string kBlock = "<task_model>\n```python\nA = [[0.0]]\n```";

// The variables llm-check reads, set for the child process and cleared afterwards.
class LlmEnv {
 public:
  explicit LlmEnv(std::vector<std::pair<std::string, std::string>> vars) : vars_(std::move(vars)) {
    for (const char* n : kAll) ::unsetenv(n);
    for (const auto& [k, v] : vars_) ::setenv(k.c_str(), v.c_str(), 1);
  }
  ~LlmEnv() {
    for (const char* n : kAll) ::unsetenv(n);
  }

 private:
  static constexpr const char* kAll[] = {"MCVERIFY_LLM_PROVIDER", "MCVERIFY_LLM_BASE_URL", "MCVERIFY_LLM_MODEL",
                                         "MCVERIFY_LLM_API_KEY",  "OPENAI_API_KEY",        "AZURE_OPENAI_API_KEY",
                                         "AZURE_OPENAI_ENDPOINT", "MCVERIFY_LLM_API_VERSION"};
  std::vector<std::pair<std::string, std::string>> vars_;
};

void expect_no_key(const CliRun& r) {
  EXPECT_EQ(r.out.find(kKey), std::string::npos) << r.out;
  EXPECT_EQ(r.err.find(kKey), std::string::npos) << r.err;
}

TEST(LlmCheckCli, ReasoningModelIsUsableAfterTheRejectedParametersAreDropped) {
  ScriptedServer server({Reply{200, completion_body(kBlock, "stop", "o4-mini-2025-04-16"), {}, {}}},
                        synth::testing::openai_reasoning_gate(kKey));
  LlmEnv env({{"MCVERIFY_LLM_BASE_URL", server.base_url()}, {"MCVERIFY_LLM_MODEL", "o4-mini"},
              {"OPENAI_API_KEY", kKey}});
  const CliRun r = run("llm-check --llm-max-tokens 500");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_EQ(server.requests(), 3);
  for (const char* s : {"profile: generic", "auth: Authorization: Bearer [key from OPENAI_API_KEY, not shown]",
                        "attempt 1: HTTP 400", "\"temperature\":0.0", "note: retry without temperature",
                        "note: retry with the token limit as max_completion_tokens",
                        "model named by the server: o4-mini-2025-04-16", "not at the requested 0.0",
                        "verdict: usable"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s << "\n" << r.out;
  expect_no_key(r);
}

TEST(LlmCheckCli, AzureJsonShowsTheUrlAndTheHeaderWithoutTheKey) {
  ScriptedServer server({Reply{200, completion_body(kBlock, "stop", "gpt-4o-2024-08-06"), {}, {}}},
                        synth::testing::azure_gate(kKey, "2024-10-21"), "/openai/deployments/mcv/chat/completions");
  LlmEnv env({{"MCVERIFY_LLM_PROVIDER", "azure"}, {"AZURE_OPENAI_ENDPOINT", server.root_url()},
              {"AZURE_OPENAI_API_KEY", kKey}});
  const CliRun r = run("llm-check --llm-model mcv --json");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["provider"], "azure");
  EXPECT_EQ(j["endpoint"], server.root_url() + "/openai/deployments/mcv/chat/completions?api-version=2024-10-21");
  EXPECT_EQ(j["auth_header"], "api-key: [key from AZURE_OPENAI_API_KEY, not shown]");
  EXPECT_EQ(j["usable"], true);
  ASSERT_EQ(j["attempts"].size(), 1u);
  EXPECT_EQ(j["attempts"][0]["served_model"], "gpt-4o-2024-08-06");
  EXPECT_FALSE(j["attempts"][0]["parameters"].contains("temperature"));
  expect_no_key(r);
}

TEST(LlmCheckCli, ExitCodesForUnusableAnswersServiceFailuresAndBadConfiguration) {
  {
    ScriptedServer server({Reply{200, completion_body("Sure! What would you like me to design?"), {}, {}}},
                          synth::testing::keyless_gate());
    LlmEnv env({{"MCVERIFY_LLM_PROVIDER", "ollama"}, {"MCVERIFY_LLM_BASE_URL", server.base_url()},
                {"MCVERIFY_LLM_MODEL", "llama3.2"}, {"OPENAI_API_KEY", kKey}});
    const CliRun r = run("llm-check");
    EXPECT_EQ(r.code, 1) << r.out << r.err;
    EXPECT_NE(r.out.find("auth: none (no key set)"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("verdict: not usable: the answer carries no block"), std::string::npos) << r.out;
  }
  {
    ScriptedServer server({Reply{200, completion_body("<task_model>\n```python\nA = [[0", "length"), {}, {}}});
    LlmEnv env({{"MCVERIFY_LLM_PROVIDER", "vllm"}, {"MCVERIFY_LLM_BASE_URL", server.base_url()},
                {"MCVERIFY_LLM_MODEL", "qwen"}});
    const CliRun r = run("llm-check");
    EXPECT_EQ(r.code, 4) << r.out << r.err;
    EXPECT_NE(r.out.find("finish_reason: length"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("cut off by the token limit"), std::string::npos) << r.out;
  }
  {
    LlmEnv env({{"MCVERIFY_LLM_PROVIDER", "llamacpp"},
                {"MCVERIFY_LLM_BASE_URL", "http://127.0.0.1:" + std::to_string(synth::testing::unused_port())},
                {"MCVERIFY_LLM_MODEL", "m"}});
    const CliRun r = run("llm-check");
    EXPECT_EQ(r.code, 4) << r.out << r.err;
    EXPECT_NE(r.out.find("cannot connect"), std::string::npos) << r.out;
  }
  {
    LlmEnv env(std::vector<std::pair<std::string, std::string>>{{"MCVERIFY_LLM_MODEL", "m"}});
    const CliRun r = run("llm-check --llm-provider azur");
    EXPECT_EQ(r.code, 2) << r.out << r.err;
    EXPECT_NE(r.err.find("did you mean \"azure\""), std::string::npos) << r.err;
  }
}

}  // namespace
}  // namespace mcv::cli_test
