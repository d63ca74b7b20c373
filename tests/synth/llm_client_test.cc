#include "synth/llm_client.h"

#include <gtest/gtest.h>

#include <ctime>
#include <filesystem>

#include "core/error.h"
#include "core/io.h"
#include "synth/replay.h"
#include "test_servers.h"
#include "test_util.h"

namespace mcv::synth {
namespace {

using namespace std::chrono_literals;
using testing::completion_body;
using testing::error_body;
using testing::expect_throw_containing;
using testing::RawServer;
using testing::Reply;
using testing::ScriptedServer;
using testing::TempDir;

const std::string kKey = "sk-test-SECRET-0123456789abcdef";
const std::vector<Message> kConversation = {{"system", "You are a control engineer."},
                                            {"user", "Design <task_model> for a cart-pole."}};

LlmConfig test_config(const std::string& base_url) {
  LlmConfig c;
  c.base_url = base_url;
  c.model = "test-model";
  c.api_key = kKey;
  c.api_key_source = "MCVERIFY_LLM_API_KEY";
  c.connect_timeout = 1000ms;
  c.request_timeout = 2000ms;
  c.max_attempts = 4;
  c.initial_backoff = 100ms;
  c.max_wait = 5000ms;
  c.jitter_seed = 7;
  return c;
}

// A clock whose sleep records the wait instead of waiting; the wall clock is fixed.
struct FakeClock {
  std::vector<std::chrono::milliseconds> sleeps;
  std::chrono::system_clock::time_point wall = std::chrono::system_clock::from_time_t(1700000000);
  LlmClock clock() {
    return {[this] { return wall; }, [this](std::chrono::milliseconds d) { sleeps.push_back(d); }};
  }
};

std::vector<Json> transcript_lines(const std::string& path) {
  std::vector<Json> out;
  for (const TranscriptEntry& e : read_transcript(path)) out.push_back(transcript_entry_to_json(e));
  return out;
}

void expect_no_key(const std::string& path) {
  const std::string text = read_text_file(path);
  EXPECT_EQ(text.find(kKey), std::string::npos) << "the API key leaked into " << path;
  EXPECT_EQ(text.find("Authorization"), std::string::npos) << "an Authorization header leaked into " << path;
  EXPECT_EQ(text.find("Bearer"), std::string::npos) << path;
}

TEST(LlmClient, SendsOpenAiRequestAndReturnsContent) {
  ScriptedServer server({{200, completion_body("<task_model>\n```python\nA = 1\n```\n"), {}, 0ms}});
  TempDir dir;
  TranscriptWriter transcript(dir.file("t.jsonl"));
  LlmConfig cfg = test_config(server.base_url());
  cfg.seed = 42;
  cfg.max_tokens = 256;
  cfg.temperature = 0.25;
  FakeClock fake;
  LlmClient client(cfg, &transcript, fake.clock());
  EXPECT_EQ(client.complete(kConversation), "<task_model>\n```python\nA = 1\n```\n");
  ASSERT_EQ(server.requests(), 1);

  const httplib::Request req = server.received().front();
  EXPECT_EQ(req.get_header_value("Authorization"), "Bearer " + kKey);
  EXPECT_EQ(req.get_header_value("Content-Type"), "application/json");
  const Json body = Json::parse(req.body);
  EXPECT_EQ(body["model"], "test-model");
  EXPECT_EQ(body["temperature"], 0.25);
  EXPECT_EQ(body["seed"], 42);
  EXPECT_EQ(body["max_tokens"], 256);
  ASSERT_EQ(body["messages"].size(), 2u);
  EXPECT_EQ(body["messages"][1]["role"], "user");
  EXPECT_EQ(body["messages"][1]["content"], kConversation[1].content);

  const auto lines = transcript_lines(dir.file("t.jsonl"));
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0]["exchange"], 1);
  EXPECT_EQ(lines[0]["attempt"], 1);
  EXPECT_EQ(lines[0]["status"], 200);
  EXPECT_EQ(lines[0]["ok"], true);
  EXPECT_EQ(lines[0]["model"], "test-model");
  EXPECT_EQ(lines[0]["finish_reason"], "stop");
  EXPECT_EQ(lines[0]["usage"]["total_tokens"], 15);
  EXPECT_EQ(lines[0]["messages_hash"], messages_hash(kConversation));
  EXPECT_GT(lines[0]["latency_ms"].get<double>(), 0.0);
  EXPECT_EQ(lines[0]["started_at"], "2023-11-14T22:13:20.000Z");  // the injected wall clock
  expect_no_key(dir.file("t.jsonl"));
  EXPECT_TRUE(fake.sleeps.empty());
}

TEST(LlmClient, NoAuthorizationHeaderWithoutKey) {
  ScriptedServer server({{200, completion_body("ok"), {}, 0ms}});
  LlmConfig cfg = test_config(server.base_url());
  cfg.api_key.clear();
  LlmClient client(cfg);
  EXPECT_EQ(client.complete(kConversation), "ok");
  EXPECT_FALSE(server.received().front().has_header("Authorization"));
}

TEST(LlmClient, Honours429RetryAfterSeconds) {
  ScriptedServer server({{429, error_body("rate limited"), {{"Retry-After", "2"}}, 0ms},
                         {200, completion_body("after the wait"), {}, 0ms}});
  TempDir dir;
  TranscriptWriter transcript(dir.file("t.jsonl"));
  FakeClock fake;
  LlmClient client(test_config(server.base_url()), &transcript, fake.clock());
  EXPECT_EQ(client.complete(kConversation), "after the wait");
  EXPECT_EQ(server.requests(), 2);
  ASSERT_EQ(fake.sleeps.size(), 1u);
  EXPECT_EQ(fake.sleeps[0], 2000ms);  // exactly what the server asked, no jitter

  const auto lines = transcript_lines(dir.file("t.jsonl"));
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0]["status"], 429);
  EXPECT_EQ(lines[0]["ok"], false);
  EXPECT_NE(lines[0]["error"].get<std::string>().find("rate limited"), std::string::npos);
  EXPECT_EQ(lines[1]["attempt"], 2);
  EXPECT_EQ(lines[1]["exchange"], 1);
  EXPECT_EQ(lines[1]["ok"], true);
  expect_no_key(dir.file("t.jsonl"));
}

TEST(LlmClient, HonoursRetryAfterHttpDateOn503) {
  FakeClock fake;
  const std::time_t later = std::chrono::system_clock::to_time_t(fake.wall) + 3;
  std::tm tm{};
  gmtime_r(&later, &tm);
  char date[64];
  std::strftime(date, sizeof date, "%a, %d %b %Y %H:%M:%S GMT", &tm);
  ScriptedServer server({{503, error_body("overloaded"), {{"Retry-After", date}}, 0ms},
                         {200, completion_body("ok"), {}, 0ms}});
  LlmClient client(test_config(server.base_url()), nullptr, fake.clock());
  EXPECT_EQ(client.complete(kConversation), "ok");
  ASSERT_EQ(fake.sleeps.size(), 1u);
  EXPECT_EQ(fake.sleeps[0], 3000ms) << "Retry-After: " << date;
}

TEST(LlmClient, RetriesServerErrorsWithSeededJitteredBackoff) {
  const auto run = [](std::uint64_t seed) {
    ScriptedServer server({{500, error_body("boom"), {}, 0ms},
                           {502, "bad gateway", {}, 0ms},
                           {500, error_body("boom"), {}, 0ms},
                           {200, completion_body("finally"), {}, 0ms}});
    LlmConfig cfg = test_config(server.base_url());
    cfg.jitter_seed = seed;
    FakeClock fake;
    LlmClient client(cfg, nullptr, fake.clock());
    EXPECT_EQ(client.complete(kConversation), "finally");
    EXPECT_EQ(server.requests(), 4);
    EXPECT_EQ(client.stats().http_attempts, 4);
    return fake.sleeps;
  };
  const auto waits = run(7);
  ASSERT_EQ(waits.size(), 3u);
  // Equal jitter: wait_k in [b_k / 2, b_k] with b_k = 100 ms * 2^(k-1).
  for (std::size_t k = 0; k < waits.size(); ++k) {
    const long b = 100L << k;
    EXPECT_GE(waits[k].count(), b / 2) << "retry " << k + 1;
    EXPECT_LE(waits[k].count(), b) << "retry " << k + 1;
  }
  EXPECT_EQ(run(7), waits) << "the same seed must give the same waits";
}

TEST(LlmClient, BackoffIsCappedByMaxWait) {
  ScriptedServer server({{500, "", {}, 0ms}, {500, "", {}, 0ms}, {500, "", {}, 0ms}, {200, completion_body("x"), {}, 0ms}});
  LlmConfig cfg = test_config(server.base_url());
  cfg.initial_backoff = 1000ms;
  cfg.max_wait = 1500ms;
  FakeClock fake;
  LlmClient client(cfg, nullptr, fake.clock());
  client.complete(kConversation);
  ASSERT_EQ(fake.sleeps.size(), 3u);
  for (const auto w : fake.sleeps) EXPECT_LE(w, 1500ms);
  EXPECT_GE(fake.sleeps[2], 750ms);  // b_3 = min(1500, 4000) = 1500 -> at least 750
}

TEST(LlmClient, GivesUpAfterMaxAttempts) {
  ScriptedServer server({{500, error_body("down"), {}, 0ms}, {500, error_body("down"), {}, 0ms},
                         {500, error_body("down"), {}, 0ms}});
  LlmConfig cfg = test_config(server.base_url());
  cfg.max_attempts = 3;
  FakeClock fake;
  LlmClient client(cfg, nullptr, fake.clock());
  try {
    client.complete(kConversation);
    FAIL() << "expected ServiceError";
  } catch (const ServiceError& e) {
    EXPECT_EQ(e.code(), ExitCode::kService);
    const std::string msg = e.what();
    EXPECT_NE(msg.find("failed after 3 attempts"), std::string::npos) << msg;
    EXPECT_NE(msg.find("HTTP 500"), std::string::npos) << msg;
    EXPECT_NE(msg.find("down"), std::string::npos) << msg;
  }
  EXPECT_EQ(server.requests(), 3);
  EXPECT_EQ(fake.sleeps.size(), 2u);
}

TEST(LlmClient, RetryAfterBeyondMaxWaitFailsAtOnce) {
  ScriptedServer server({{429, error_body("quota"), {{"Retry-After", "3600"}}, 0ms}});
  FakeClock fake;
  LlmClient client(test_config(server.base_url()), nullptr, fake.clock());
  expect_throw_containing<ServiceError>([&] { client.complete(kConversation); },
                                        {"HTTP 429", "3600000 ms", "maximum wait of 5000 ms"});
  EXPECT_EQ(server.requests(), 1);
  EXPECT_TRUE(fake.sleeps.empty());
}

TEST(LlmClient, TimeoutIsReportedAndRetried) {
  // The server sleeps well past the client's 250 ms request timeout on the first request only.
  ScriptedServer server({{200, completion_body("late"), {}, 700ms}, {200, completion_body("on time"), {}, 0ms}});
  LlmConfig cfg = test_config(server.base_url());
  cfg.request_timeout = 250ms;
  TempDir dir;
  TranscriptWriter transcript(dir.file("t.jsonl"));
  FakeClock fake;
  LlmClient client(cfg, &transcript, fake.clock());
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(client.complete(kConversation), "on time");
  const auto elapsed = std::chrono::steady_clock::now() - t0;
  EXPECT_LT(elapsed, 650ms) << "the client must give up at its timeout, not wait for the server";
  const auto lines = transcript_lines(dir.file("t.jsonl"));
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_NE(lines[0]["error"].get<std::string>().find("timed out"), std::string::npos) << lines[0].dump();
  EXPECT_EQ(lines[0]["status"], 0);
}

TEST(LlmClient, TimeoutOnLastAttemptThrows) {
  ScriptedServer server({{200, completion_body("late"), {}, 700ms}});
  LlmConfig cfg = test_config(server.base_url());
  cfg.request_timeout = 250ms;
  cfg.max_attempts = 1;
  LlmClient client(cfg, nullptr, FakeClock().clock());
  expect_throw_containing<ServiceError>([&] { client.complete(kConversation); },
                                        {"timed out", "request timeout 250 ms", "after 1 attempts"});
}

TEST(LlmClient, MalformedJsonIsNotRetried) {
  ScriptedServer server({{200, "{\"choices\": [ {\"message\": ", {}, 0ms}});
  FakeClock fake;
  LlmClient client(test_config(server.base_url()), nullptr, fake.clock());
  expect_throw_containing<ServiceError>([&] { client.complete(kConversation); },
                                        {"malformed JSON", "body starts: {\"choices\""});
  EXPECT_EQ(server.requests(), 1);
}

TEST(LlmClient, MissingContentIsReported) {
  ScriptedServer server({{200, R"({"choices": [{"message": {"role": "assistant", "content": null}}]})", {}, 0ms},
                         {200, R"({"choices": []})", {}, 0ms}});
  LlmClient client(test_config(server.base_url()), nullptr, FakeClock().clock());
  expect_throw_containing<ServiceError>([&] { client.complete(kConversation); }, {"choices[0].message.content"});
  expect_throw_containing<ServiceError>([&] { client.complete(kConversation); }, {"choices[0].message.content"});
}

TEST(LlmClient, Unauthorized401NeverShowsTheKey) {
  // A careless server echoes the key; neither the error nor the transcript may repeat it.
  ScriptedServer server({{401, error_body("Incorrect API key provided: " + kKey), {}, 0ms}});
  TempDir dir;
  TranscriptWriter transcript(dir.file("t.jsonl"));
  FakeClock fake;
  LlmClient client(test_config(server.base_url()), &transcript, fake.clock());
  const std::string msg = expect_throw_containing<ServiceError>(
      [&] { client.complete(kConversation); }, {"authentication failed: check MCVERIFY_LLM_API_KEY", "HTTP 401"});
  EXPECT_EQ(msg.find(kKey), std::string::npos) << msg;
  EXPECT_NE(msg.find("[redacted]"), std::string::npos) << msg;
  EXPECT_EQ(server.requests(), 1) << "401 must not be retried";
  expect_no_key(dir.file("t.jsonl"));
}

TEST(LlmClient, UnauthorizedNamesTheFallbackKeyVariable) {
  ScriptedServer server({{401, error_body("no"), {}, 0ms}});
  LlmConfig cfg = test_config(server.base_url());
  cfg.api_key_source = "OPENAI_API_KEY";
  LlmClient client(cfg, nullptr, FakeClock().clock());
  expect_throw_containing<ServiceError>([&] { client.complete(kConversation); },
                                        {"check MCVERIFY_LLM_API_KEY", "taken from OPENAI_API_KEY"});
}

TEST(LlmClient, NotFound404NamesUrlAndModel) {
  ScriptedServer server({{404, error_body("The model `test-model` does not exist"), {}, 0ms}});
  LlmClient client(test_config(server.base_url()), nullptr, FakeClock().clock());
  expect_throw_containing<ServiceError>(
      [&] { client.complete(kConversation); },
      {"model or endpoint not found: " + server.base_url() + "/chat/completions, model test-model"});
  EXPECT_EQ(server.requests(), 1);
}

TEST(LlmClient, OtherClientErrorsShowTheServerMessage) {
  ScriptedServer server({{400, error_body("max_tokens is too large"), {}, 0ms}});
  LlmClient client(test_config(server.base_url()), nullptr, FakeClock().clock());
  expect_throw_containing<ServiceError>([&] { client.complete(kConversation); },
                                        {"HTTP 400", "max_tokens is too large"});
  EXPECT_EQ(server.requests(), 1);
}

std::string raw_response(const std::string& body, std::size_t declared_length) {
  return "HTTP/1.1 200 OK\r\nContent-Type: application/json\r\nContent-Length: " + std::to_string(declared_length) +
         "\r\nConnection: close\r\n\r\n" + body;
}

TEST(LlmClient, TruncatedBodyIsDetected) {
  const std::string full = completion_body("complete answer");
  const std::string cut = full.substr(0, full.size() / 2);
  RawServer server({raw_response(cut, full.size())});
  LlmConfig cfg = test_config(server.base_url());
  cfg.max_attempts = 1;
  LlmClient client(cfg, nullptr, FakeClock().clock());
  expect_throw_containing<ServiceError>(
      [&] { client.complete(kConversation); },
      {"truncated response", "received " + std::to_string(cut.size()) + " of " + std::to_string(full.size())});
}

TEST(LlmClient, TruncatedBodyIsRetried) {
  const std::string full = completion_body("complete answer");
  RawServer server({raw_response(full.substr(0, 20), full.size()), raw_response(full, full.size())});
  FakeClock fake;
  LlmClient client(test_config(server.base_url()), nullptr, fake.clock());
  EXPECT_EQ(client.complete(kConversation), "complete answer");
  EXPECT_EQ(server.connections(), 2);
  EXPECT_EQ(fake.sleeps.size(), 1u);
}

TEST(LlmClient, OversizedResponseIsRefused) {
  ScriptedServer server({{200, completion_body(std::string(5000, 'x')), {}, 0ms}});
  LlmConfig cfg = test_config(server.base_url());
  cfg.max_response_bytes = 1000;
  LlmClient client(cfg, nullptr, FakeClock().clock());
  expect_throw_containing<ServiceError>([&] { client.complete(kConversation); }, {"exceeds the limit of 1000 bytes"});
  EXPECT_EQ(server.requests(), 1);
}

TEST(LlmClient, ConnectionRefusedIsReported) {
  LlmConfig cfg = test_config("http://127.0.0.1:" + std::to_string(testing::unused_port()) + "/v1");
  cfg.max_attempts = 2;
  FakeClock fake;
  LlmClient client(cfg, nullptr, fake.clock());
  expect_throw_containing<ServiceError>([&] { client.complete(kConversation); },
                                        {"cannot connect", "after 2 attempts"});
}

TEST(LlmClient, OnlyHttpAndHttpsAreAccepted) {
  LlmConfig cfg = test_config("file:///etc");
  expect_throw_containing<InputError>([&] { LlmClient client(cfg); }, {"expected an http:// or https:// URL"});
}

TEST(LlmClient, CacheHitAvoidsSecondRequest) {
  ScriptedServer server({{200, completion_body("first answer"), {}, 0ms}, {200, completion_body("second"), {}, 0ms},
                         {200, completion_body("third"), {}, 0ms}});
  TempDir dir;
  TranscriptWriter transcript(dir.file("t.jsonl"));
  LlmConfig cfg = test_config(server.base_url());
  cfg.cache_dir = dir.file("cache");
  {
    LlmClient client(cfg, &transcript, FakeClock().clock());
    EXPECT_EQ(client.complete(kConversation), "first answer");
    EXPECT_EQ(client.complete(kConversation), "first answer");
    EXPECT_EQ(server.requests(), 1);
    EXPECT_EQ(client.stats().cache_hits, 1);
    const std::string key = ResponseCache::key(client.cache_request(kConversation));
    EXPECT_TRUE(std::filesystem::exists(dir.file("cache/" + key + ".json")));
    expect_no_key(dir.file("cache/" + key + ".json"));
  }
  {
    LlmClient again(cfg, &transcript, FakeClock().clock());  // a new process would see the same files
    EXPECT_EQ(again.complete(kConversation), "first answer");
    EXPECT_EQ(server.requests(), 1);
  }
  cfg.temperature = 0.7;  // a different request: a different key
  LlmClient warmer(cfg, &transcript, FakeClock().clock());
  EXPECT_EQ(warmer.complete(kConversation), "second");
  EXPECT_EQ(server.requests(), 2);

  const auto lines = transcript_lines(dir.file("t.jsonl"));
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[1]["cached"], true);
  EXPECT_EQ(lines[1]["attempt"], 0);
  EXPECT_EQ(lines[3]["exchange"], 4);
  expect_no_key(dir.file("t.jsonl"));
}

TEST(LlmClient, CorruptCacheEntryIsNamed) {
  TempDir dir;
  ScriptedServer server({});
  LlmConfig cfg = test_config(server.base_url());
  cfg.cache_dir = dir.file("cache");
  LlmClient client(cfg, nullptr, FakeClock().clock());
  const std::string key = ResponseCache::key(client.cache_request(kConversation));
  write_file_atomic(dir.file("cache/" + key + ".json"), "{\"key\": \"other\"}");
  expect_throw_containing<InputError>([&] { client.complete(kConversation); },
                                      {key + ".json", "corrupt response-cache entry"});
  EXPECT_EQ(server.requests(), 0);
}

// The one test that really waits: a real Retry-After of 1 s is honoured with the real clock.
TEST(LlmClient, RealRetryAfterOneSecondIsHonoured) {
  ScriptedServer server({{429, error_body("slow down"), {{"Retry-After", "1"}}, 0ms},
                         {200, completion_body("ok"), {}, 0ms}});
  LlmClient client(test_config(server.base_url()));
  EXPECT_EQ(client.complete(kConversation), "ok");
  const auto arrivals = server.arrivals();
  ASSERT_EQ(arrivals.size(), 2u);
  EXPECT_GE(arrivals[1] - arrivals[0], 1000ms);
  EXPECT_LT(arrivals[1] - arrivals[0], 3000ms);  // generous bound for a loaded 2-core machine
}

TEST(LlmConfig, FromEnvironmentAndPrecedence) {
  std::map<std::string, std::string> env = {{"MCVERIFY_LLM_BASE_URL", "http://127.0.0.1:11434/v1"},
                                            {"MCVERIFY_LLM_MODEL", "llama3"},
                                            {"OPENAI_API_KEY", "sk-openai"}};
  const auto lookup = [&](const char* name) -> const char* {
    const auto it = env.find(name);
    return it == env.end() ? nullptr : it->second.c_str();
  };
  LlmConfig c = LlmConfig::from_environment(lookup);
  EXPECT_EQ(c.base_url, "http://127.0.0.1:11434/v1");
  EXPECT_EQ(c.model, "llama3");
  EXPECT_EQ(c.api_key, "sk-openai");
  EXPECT_EQ(c.api_key_source, "OPENAI_API_KEY");
  env["MCVERIFY_LLM_API_KEY"] = "sk-mcverify";
  c = LlmConfig::from_environment(lookup);
  EXPECT_EQ(c.api_key, "sk-mcverify");
  EXPECT_EQ(c.api_key_source, "MCVERIFY_LLM_API_KEY");
  EXPECT_NO_THROW(c.validate());

  env.clear();
  c = LlmConfig::from_environment(lookup);
  EXPECT_EQ(c.provider, "generic");
  EXPECT_EQ(c.effective_base_url(), "https://api.openai.com/v1");
  EXPECT_TRUE(c.api_key.empty());
  expect_throw_containing<InputError>([&] { c.validate(); }, {"MCVERIFY_LLM_MODEL"});
  c.model = "m";
  c.temperature = 3;
  expect_throw_containing<InputError>([&] { c.validate(); }, {"temperature", "[0, 2]"});
}

// --- provider profiles and adapting parameters (issue 16) -------------------------------------------------------

using testing::azure_gate;
using testing::keyless_gate;
using testing::openai_reasoning_gate;

std::function<const char*(const char*)> env_lookup(const std::map<std::string, std::string>& env) {
  return [&env](const char* name) -> const char* {
    const auto it = env.find(name);
    return it == env.end() ? nullptr : it->second.c_str();
  };
}

Json body_of(const httplib::Request& req) { return Json::parse(req.body); }

TEST(LlmClient, GenericProfileKeepsTodaysRequest) {
  ScriptedServer server({{200, completion_body("ok"), {}, 0ms}});
  LlmClient client(test_config(server.base_url()), nullptr, FakeClock().clock());
  client.complete(kConversation);
  const Json body = body_of(server.received().front());
  EXPECT_EQ(body["temperature"], 0.0) << body.dump();
  EXPECT_FALSE(body.contains("seed"));
  EXPECT_FALSE(body.contains("max_tokens"));
  EXPECT_FALSE(body.contains("max_completion_tokens"));
  EXPECT_FALSE(body.contains("reasoning_effort"));
}

TEST(LlmClient, OpenAiProfileSendsOnlyWhatWasSetAndTheLimitAsMaxCompletionTokens) {
  ScriptedServer server({{200, completion_body("ok"), {}, 0ms}, {200, completion_body("ok"), {}, 0ms}},
                        openai_reasoning_gate(kKey));
  LlmConfig cfg = test_config(server.base_url());
  cfg.provider = "openai";
  cfg.max_tokens = 300;
  cfg.reasoning_effort = "low";
  LlmClient client(cfg, nullptr, FakeClock().clock());
  EXPECT_EQ(client.complete(kConversation), "ok");
  EXPECT_EQ(server.requests(), 1) << "nothing the reasoning model rejects is sent";
  const Json body = body_of(server.received().front());
  EXPECT_FALSE(body.contains("temperature"));
  EXPECT_FALSE(body.contains("max_tokens"));
  EXPECT_EQ(body["max_completion_tokens"], 300);
  EXPECT_EQ(body["reasoning_effort"], "low");
  EXPECT_EQ(client.describe(), "llm: model test-model at " + server.base_url() + " (provider openai)");
  EXPECT_TRUE(client.service_notes().empty());
}

TEST(LlmClient, RejectedParametersAreAdjustedOnceAndSaidPlainly) {
  // Today's request (temperature 0, max_tokens) against a reasoning model: OpenAI's two 400s, then the answer.
  ScriptedServer server(
      {{200, completion_body("first", "stop", "o3-mini-2025-01-31",
                             R"({"prompt_tokens": 40, "completion_tokens": 300, "total_tokens": 340,
                                 "completion_tokens_details": {"reasoning_tokens": 256}})"),
        {}, 0ms},
       {200, completion_body("second", "stop", "o3-mini-2025-01-31"), {}, 0ms}},
      openai_reasoning_gate(kKey));
  TempDir dir;
  TranscriptWriter transcript(dir.file("t.jsonl"));
  LlmConfig cfg = test_config(server.base_url());
  cfg.max_tokens = 1000;
  cfg.cache_dir = dir.file("cache");
  FakeClock fake;
  LlmClient client(cfg, &transcript, fake.clock());
  EXPECT_EQ(client.complete(kConversation), "first");
  ASSERT_EQ(server.requests(), 3);
  EXPECT_TRUE(fake.sleeps.empty()) << "an adjusted request is sent at once";
  const Json third = body_of(server.received()[2]);
  EXPECT_FALSE(third.contains("temperature"));
  EXPECT_FALSE(third.contains("max_tokens"));
  EXPECT_EQ(third["max_completion_tokens"], 1000);

  // The adjustments hold for the rest of the run: the next exchange is one request.
  EXPECT_EQ(client.complete({{"user", "again"}}), "second");
  EXPECT_EQ(server.requests(), 4);

  const std::vector<std::string> notes = client.service_notes();
  ASSERT_EQ(notes.size(), 3u);
  EXPECT_EQ(notes[0], "the server named the model of its answers: o3-mini-2025-01-31 (requested: test-model)");
  EXPECT_NE(notes[1].find("rejected temperature = 0.0"), std::string::npos) << notes[1];
  EXPECT_NE(notes[1].find("Only the default (1) value is supported"), std::string::npos) << notes[1];
  EXPECT_NE(notes[1].find("not at the requested 0.0"), std::string::npos) << notes[1];
  EXPECT_NE(notes[2].find("sent as max_completion_tokens"), std::string::npos) << notes[2];

  const auto lines = transcript_lines(dir.file("t.jsonl"));
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[0]["status"], 400);
  EXPECT_EQ(lines[0]["ok"], false);
  EXPECT_EQ(lines[0]["parameters"]["temperature"], 0.0);
  EXPECT_EQ(lines[1]["note"].get<std::string>().rfind("retry without temperature", 0), 0u) << lines[1].dump();
  EXPECT_EQ(lines[2]["note"].get<std::string>().rfind("retry with the token limit as max_completion_tokens", 0), 0u);
  EXPECT_EQ(lines[2]["ok"], true);
  EXPECT_EQ(lines[2]["served_model"], "o3-mini-2025-01-31");
  EXPECT_EQ(lines[2]["usage"]["completion_tokens_details"]["reasoning_tokens"], 256);
  EXPECT_EQ(lines[3]["parameters"], (Json{{"model", "test-model"}, {"max_completion_tokens", 1000}}));
  expect_no_key(dir.file("t.jsonl"));
  // Replay takes the two answers and skips the rejected attempts.
  transcript.finish();  // a finished run's transcript ends with its end record (replay requires it)
  ReplaySource replay(dir.file("t.jsonl"));
  EXPECT_EQ(replay.size(), 2u);
  EXPECT_EQ(replay.complete(kConversation), "first");

  const ChatUsage u = client.usage();
  EXPECT_EQ(u.reports, 2);  // the two answers; the 400s carry no usage
  EXPECT_EQ(u.prompt_tokens, 50);
  EXPECT_EQ(u.completion_tokens, 305);
  EXPECT_EQ(u.reasoning_tokens, 256);
  EXPECT_EQ(u.reasoning_reports, 1);

  // The answer is cached under the request as sent, so a new client that learns the same finds it.
  LlmClient again(cfg, nullptr, FakeClock().clock());
  EXPECT_EQ(again.complete(kConversation), "first");
  EXPECT_EQ(server.requests(), 6) << "two 400s again, then the cache";
  EXPECT_EQ(again.stats().cache_hits, 1);
}

TEST(LlmClient, ARejectionOfAParameterNotSentIsAnError) {
  // A 400 naming seed when no seed was sent, and then naming a parameter a second time: nothing to adjust.
  const std::string seed_body =
      R"({"error": {"message": "Unsupported parameter: 'seed' is not supported with this model.",
          "type": "invalid_request_error", "param": "seed", "code": "unsupported_parameter"}})";
  ScriptedServer server({{400, seed_body, {}, 0ms}});
  LlmClient client(test_config(server.base_url()), nullptr, FakeClock().clock());
  expect_throw_containing<ServiceError>([&] { client.complete(kConversation); }, {"HTTP 400", "'seed'"});
  EXPECT_EQ(server.requests(), 1);

  const std::string temp_body =
      R"({"error": {"message": "Unsupported value: 'temperature' does not support 0.0 with this model.",
          "type": "invalid_request_error", "param": "temperature", "code": "unsupported_value"}})";
  ScriptedServer stubborn({{400, temp_body, {}, 0ms}, {400, temp_body, {}, 0ms}});
  LlmClient second(test_config(stubborn.base_url()), nullptr, FakeClock().clock());
  expect_throw_containing<ServiceError>([&] { second.complete(kConversation); }, {"HTTP 400", "'temperature'"});
  EXPECT_EQ(stubborn.requests(), 2) << "one retry without temperature, then the error";
}

TEST(LlmClient, RejectionNamedOnlyInTheMessageIsUnderstood) {
  // Some proxies keep OpenAI's message but drop "param" and "code".
  ScriptedServer server({{400, error_body("Unsupported parameter: 'max_tokens' is not supported with this model. "
                                          "Use 'max_completion_tokens' instead."),
                          {}, 0ms},
                         {200, completion_body("ok"), {}, 0ms}});
  LlmConfig cfg = test_config(server.base_url());
  cfg.max_tokens = 64;
  LlmClient client(cfg, nullptr, FakeClock().clock());
  EXPECT_EQ(client.complete(kConversation), "ok");
  EXPECT_EQ(body_of(server.received()[1])["max_completion_tokens"], 64);
}

TEST(LlmClient, AnswerCutOffByTheLimitIsRetriedWithTwiceTheLimitAndNeverCached) {
  ScriptedServer server({{200, completion_body("<task_model>\n```python\nA = [[0", "length"), {}, 0ms},
                         {200, completion_body("complete"), {}, 0ms}});
  TempDir dir;
  TranscriptWriter transcript(dir.file("t.jsonl"));
  LlmConfig cfg = test_config(server.base_url());
  cfg.max_tokens = 200;
  cfg.cache_dir = dir.file("cache");
  LlmClient client(cfg, &transcript, FakeClock().clock());
  EXPECT_EQ(client.complete(kConversation), "complete");
  ASSERT_EQ(server.requests(), 2);
  EXPECT_EQ(body_of(server.received()[1])["max_tokens"], 400);
  const auto lines = transcript_lines(dir.file("t.jsonl"));
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0]["ok"], false) << "a cut-off answer is never the accepted one (replay skips it)";
  EXPECT_EQ(lines[0]["finish_reason"], "length");
  EXPECT_NE(lines[0]["error"].get<std::string>().find("cut off by the token limit"), std::string::npos);
  EXPECT_EQ(lines[1]["note"], "retry with max_tokens = 400: the previous answer was cut off by the token limit of 200");
  ASSERT_EQ(client.service_notes().size(), 1u);
  EXPECT_NE(client.service_notes()[0].find("cut off"), std::string::npos);
  // Only the complete answer is cached, under the request that got it.
  std::size_t files = 0;
  for (const auto& f : std::filesystem::directory_iterator(dir.file("cache"))) {
    ++files;
    EXPECT_EQ(read_json_file(f.path().string())["response"], "complete");
  }
  EXPECT_EQ(files, 1u);
}

TEST(LlmClient, AnswerCutOffWithoutALimitOrTwiceIsAServiceFailure) {
  ScriptedServer server({{200, completion_body("partial", "length"), {}, 0ms}});
  TempDir dir;
  LlmConfig cfg = test_config(server.base_url());
  cfg.cache_dir = dir.file("cache");
  LlmClient client(cfg, nullptr, FakeClock().clock());
  expect_throw_containing<ServiceError>([&] { client.complete(kConversation); },
                                        {"cut off by the token limit", "no limit was set", "--llm-max-tokens"});
  EXPECT_TRUE(std::filesystem::is_empty(dir.file("cache")));

  ScriptedServer twice({{200, completion_body("partial", "length"), {}, 0ms},
                        {200, completion_body("still partial", "length"), {}, 0ms}});
  cfg = test_config(twice.base_url());
  cfg.max_tokens = 50;
  LlmClient again(cfg, nullptr, FakeClock().clock());
  expect_throw_containing<ServiceError>([&] { again.complete(kConversation); },
                                        {"cut off", "even with the limit raised to 100"});
  EXPECT_EQ(twice.requests(), 2);
}

TEST(LlmClient, AzureProfileUsesDeploymentUrlApiKeyHeaderAndApiVersion) {
  const std::string retry_body =
      R"({"error": {"code": "429", "message": "Requests to the ChatCompletions_Create Operation under Azure OpenAI )"
      R"(API version 2024-10-21 have exceeded token rate limit of your current OpenAI S0 pricing tier. Please retry )"
      R"(after 2 seconds."}})";
  ScriptedServer server({{429, retry_body, {{"Retry-After", "2"}, {"retry-after-ms", "1500"}}, 0ms},
                         {200, completion_body("ok", "stop", "gpt-4o-2024-08-06"), {}, 0ms}},
                        azure_gate(kKey, "2024-10-21"), "/openai/deployments/mcv-gpt4o/chat/completions");
  LlmConfig cfg = test_config(server.root_url() + "/");
  cfg.provider = "azure";
  cfg.model = "mcv-gpt4o";
  FakeClock fake;
  LlmClient client(cfg, nullptr, fake.clock());
  EXPECT_EQ(client.endpoint(), server.root_url() + "/openai/deployments/mcv-gpt4o/chat/completions?api-version=2024-10-21");
  EXPECT_EQ(client.auth_header_shown(), "api-key: [key from MCVERIFY_LLM_API_KEY, not shown]");
  EXPECT_EQ(client.complete(kConversation), "ok");
  ASSERT_EQ(server.requests(), 2);
  ASSERT_EQ(fake.sleeps.size(), 1u);
  EXPECT_EQ(fake.sleeps[0], 1500ms) << "retry-after-ms is the more precise of Azure's two headers";
  const httplib::Request req = server.received()[1];
  EXPECT_EQ(req.get_header_value("api-key"), kKey);
  EXPECT_FALSE(req.has_header("Authorization"));
  EXPECT_FALSE(body_of(req).contains("temperature"));

  // A wrong api-version gets Azure's 404, named with the URL.
  ScriptedServer strict({}, azure_gate(kKey, "2025-01-01"), "/openai/deployments/mcv-gpt4o/chat/completions");
  cfg.base_url = strict.root_url();
  LlmClient wrong(cfg, nullptr, FakeClock().clock());
  expect_throw_containing<ServiceError>([&] { wrong.complete(kConversation); },
                                        {"not found", "api-version=2024-10-21", "Resource not found"});
}

TEST(LlmConfig, ProfilesFromTheEnvironment) {
  std::map<std::string, std::string> env = {{"MCVERIFY_LLM_PROVIDER", "azure"},
                                            {"AZURE_OPENAI_ENDPOINT", "https://res.openai.azure.com"},
                                            {"AZURE_OPENAI_API_KEY", "azure-key"},
                                            {"OPENAI_API_KEY", "sk-openai"},
                                            {"MCVERIFY_LLM_MODEL", "dep"}};
  LlmConfig c = LlmConfig::from_environment(env_lookup(env));
  EXPECT_EQ(c.provider, "azure");
  EXPECT_EQ(c.effective_base_url(), "https://res.openai.azure.com");
  EXPECT_EQ(c.api_key, "azure-key");
  EXPECT_EQ(c.api_key_source, "AZURE_OPENAI_API_KEY");
  EXPECT_EQ(c.effective_api_version(), "2024-10-21");
  EXPECT_NO_THROW(c.validate());
  env.erase("AZURE_OPENAI_ENDPOINT");
  c = LlmConfig::from_environment(env_lookup(env));
  expect_throw_containing<InputError>([&] { c.validate(); }, {"azure profile has none", "MCVERIFY_LLM_BASE_URL"});

  // Local servers never pick up a hosted service's key, and have their own default URLs.
  const std::map<std::string, std::string> urls = {{"ollama", "http://127.0.0.1:11434/v1"},
                                                   {"vllm", "http://127.0.0.1:8000/v1"},
                                                   {"llamacpp", "http://127.0.0.1:8080/v1"}};
  for (const auto& [name, url] : urls) {
    c = LlmConfig::from_environment(env_lookup(env), name);  // the argument (the flag) beats MCVERIFY_LLM_PROVIDER
    EXPECT_EQ(c.provider, name);
    EXPECT_TRUE(c.api_key.empty()) << name << " took " << c.api_key_source;
    EXPECT_EQ(c.effective_base_url(), url);
  }
  c = LlmConfig::from_environment(env_lookup(env), "openai");
  EXPECT_EQ(c.api_key_source, "OPENAI_API_KEY");

  expect_throw_containing<InputError>([&] { LlmConfig::from_environment(env_lookup(env), "olama"); },
                                      {"LLM provider \"olama\"", "did you mean \"ollama\"", "generic, openai"});
  c.reasoning_effort = "hihg";
  expect_throw_containing<InputError>([&] { c.validate(); }, {"reasoning effort \"hihg\"", "minimal"});
}

TEST(LlmClient, LocalServersErrorBodiesAreShown) {
  // vLLM (before 0.8) puts its error at the top level; llama.cpp answers 503 while the model loads.
  const std::string vllm_400 =
      R"({"object": "error", "message": "This model's maximum context length is 4096 tokens. However, you )"
      R"(requested 5000 tokens (1000 in the messages, 4000 in the completion).", "type": "BadRequestError", )"
      R"("param": null, "code": 400})";
  ScriptedServer vllm({{400, vllm_400, {}, 0ms}}, keyless_gate());
  LlmConfig cfg = test_config(vllm.base_url());
  cfg.provider = "vllm";
  cfg.api_key.clear();
  LlmClient client(cfg, nullptr, FakeClock().clock());
  expect_throw_containing<ServiceError>([&] { client.complete(kConversation); },
                                        {"HTTP 400", "maximum context length is 4096 tokens"});

  const std::string loading = R"({"error": {"code": 503, "message": "Loading model", "type": "unavailable_error"}})";
  ScriptedServer llama({{503, loading, {}, 0ms}, {200, completion_body("ok", "stop", "qwen2.5-7b-instruct"), {}, 0ms}},
                       keyless_gate());
  cfg = test_config(llama.base_url());
  cfg.provider = "llamacpp";
  cfg.api_key.clear();
  FakeClock fake;
  LlmClient l(cfg, nullptr, fake.clock());
  EXPECT_EQ(l.complete(kConversation), "ok");
  EXPECT_EQ(fake.sleeps.size(), 1u);
  EXPECT_EQ(body_of(llama.received()[1])["temperature"], 0.0) << "local servers accept temperature 0";
  EXPECT_NE(l.last_attempts().front().error.find("Loading model"), std::string::npos);
}

TEST(ChatUsage, ReadsOpenAiAndLocalUsageObjects) {
  const ChatUsage openai = usage_from_json(Json::parse(
      R"({"prompt_tokens": 12, "completion_tokens": 340, "completion_tokens_details": {"reasoning_tokens": 320}})"));
  EXPECT_EQ(openai.prompt_tokens, 12);
  EXPECT_EQ(openai.completion_tokens, 340);
  EXPECT_EQ(openai.reasoning_tokens, 320);
  EXPECT_EQ(openai.reasoning_reports, 1);
  const ChatUsage local = usage_from_json(Json::parse(R"({"prompt_tokens": 7, "completion_tokens": 3})"));
  EXPECT_EQ(local.reports, 1);
  EXPECT_EQ(local.reasoning_reports, 0);
  EXPECT_EQ(usage_from_json(Json()).reports, 0);
}

TEST(LlmClient, DescribeHidesCredentials) {
  LlmConfig cfg = test_config("https://user:hunter2@example.invalid/v1/");
  LlmClient client(cfg);
  EXPECT_EQ(client.endpoint(), "https://user:hunter2@example.invalid/v1/chat/completions");
  EXPECT_EQ(client.describe(), "llm: model test-model at https://***@example.invalid/v1/");
  EXPECT_EQ(client.describe().find(kKey), std::string::npos);
}

TEST(RetryAfter, ParsesSecondsAndDates) {
  const auto now = std::chrono::system_clock::from_time_t(784111777);  // Sun, 06 Nov 1994 08:49:37 GMT
  EXPECT_EQ(parse_retry_after("120", now), 120000ms);
  EXPECT_EQ(parse_retry_after(" 0 ", now), 0ms);
  EXPECT_EQ(parse_retry_after("Sun, 06 Nov 1994 08:49:47 GMT", now), 10000ms);
  EXPECT_EQ(parse_retry_after("Sun, 06 Nov 1994 08:49:27 GMT", now), 0ms);  // in the past
  EXPECT_FALSE(parse_retry_after("soon", now).has_value());
  EXPECT_FALSE(parse_retry_after("", now).has_value());
}

}  // namespace
}  // namespace mcv::synth
