#include "synth/llm_client.h"

#include <gtest/gtest.h>

#include <ctime>
#include <filesystem>

#include "core/error.h"
#include "core/io.h"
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
  EXPECT_EQ(c.base_url, "https://api.openai.com/v1");
  EXPECT_TRUE(c.api_key.empty());
  expect_throw_containing<InputError>([&] { c.validate(); }, {"MCVERIFY_LLM_MODEL"});
  c.model = "m";
  c.temperature = 3;
  expect_throw_containing<InputError>([&] { c.validate(); }, {"temperature", "[0, 2]"});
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
