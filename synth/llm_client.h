#pragma once
// An OpenAI-compatible chat-completions client over libcurl: hosted models and local servers (Ollama, vLLM,
// llama.cpp server) alike.
//
// Request:  POST {base_url}/chat/completions
//           {"model", "messages": [{"role", "content"}...], "temperature", "seed"?, "max_tokens"?}
// Answer:   choices[0].message.content.
// Retries:  timeouts, connection failures, truncated bodies, HTTP 408, 429 and 5xx are retried up to
//           max_attempts in total. The wait before retry k (k = 1, 2, ...) is the server's Retry-After when it
//           sent one (seconds or HTTP-date), otherwise "equal jitter" exponential backoff:
//             b_k = min(max_wait, initial_backoff * 2^(k-1)),  wait_k = b_k / 2 + U[0, b_k / 2],
//           with U drawn from a seeded RNG (jitter_seed), so runs are reproducible. A Retry-After longer than
//           max_wait fails at once with a message saying so (waiting less than the server asks only earns
//           another 429).
// Errors:   every failure throws mcv::ServiceError (exit code 4) with an actionable message; 401/403, 404,
//           other 4xx and malformed responses are not retried. The API key is never printed, logged or written.
// Records:  every HTTP attempt and every cache hit is one transcript line (transcript.h); successful answers
//           are stored in the response cache (cache.h) when a cache folder is configured.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/io.h"
#include "core/rng.h"
#include "synth/cache.h"
#include "synth/chat.h"
#include "synth/transcript.h"

namespace mcv::synth {

struct LlmConfig {
  std::string base_url = "https://api.openai.com/v1";  // the request goes to base_url + "/chat/completions"
  std::string model;                                    // required
  std::string api_key;         // empty: no Authorization header (typical for local servers)
  std::string api_key_source;  // where the key came from, for messages ("MCVERIFY_LLM_API_KEY", "--llm-api-key")
  double temperature = 0.0;    // in [0, 2]
  std::optional<std::int64_t> seed;     // sent when set (servers that support it answer reproducibly)
  std::optional<int> max_tokens;        // sent when set; > 0
  std::chrono::milliseconds connect_timeout{10'000};   // TCP/TLS connect, per attempt
  std::chrono::milliseconds request_timeout{300'000};  // whole attempt, connect included
  int max_attempts = 4;                                // total HTTP attempts per exchange, in [1, 20]
  std::chrono::milliseconds initial_backoff{1'000};    // b_1
  std::chrono::milliseconds max_wait{60'000};          // cap of every wait between attempts
  std::uint64_t jitter_seed = 0;                       // seeds the backoff jitter
  std::size_t max_response_bytes = 16u << 20;          // larger bodies are refused
  std::string cache_dir;                               // empty: no response cache

  // Defaults, then the environment: MCVERIFY_LLM_BASE_URL, MCVERIFY_LLM_MODEL, and the key from
  // MCVERIFY_LLM_API_KEY or else OPENAI_API_KEY. Callers apply command-line flags on top (flags override).
  // `getenv` is injectable for tests.
  static LlmConfig from_environment(const std::function<const char*(const char*)>& getenv = nullptr);

  // Throws InputError naming the setting (and its flag / environment variable) when a value is unusable.
  void validate() const;
};

// Time sources of the client. Tests inject a sleep that records instead of waiting.
struct LlmClock {
  std::function<std::chrono::system_clock::time_point()> wall_now;  // for timestamps and HTTP-date Retry-After
  std::function<void(std::chrono::milliseconds)> sleep_for;         // the waits between attempts
  static LlmClock real();
};

class LlmClient : public ChatSource {
 public:
  // Validates `config` (InputError) and prepares one curl easy handle (http/https only, no signals).
  // `transcript` (nullable, not owned) must outlive the client.
  explicit LlmClient(LlmConfig config, TranscriptWriter* transcript = nullptr, LlmClock clock = LlmClock::real());
  ~LlmClient() override;
  LlmClient(const LlmClient&) = delete;
  LlmClient& operator=(const LlmClient&) = delete;

  // Throws InputError when messages is empty; ServiceError as described above.
  std::string complete(const std::vector<Message>& messages) override;
  std::string name() const override { return "llm"; }
  std::string describe() const override;  // "llm: model M at URL" (URL without user-info)

  // The JSON body sent for `messages`.
  Json request_body(const std::vector<Message>& messages) const;
  // The part of the request that keys the response cache: {"model","messages","temperature","seed","max_tokens"}.
  Json cache_request(const std::vector<Message>& messages) const;
  // base_url + "/chat/completions" (one slash between them).
  std::string endpoint() const { return endpoint_; }

  struct Stats {
    int http_attempts = 0;                        // requests actually sent
    int cache_hits = 0;
    std::vector<std::chrono::milliseconds> waits;  // every wait between attempts, in order
  };
  const Stats& stats() const { return stats_; }
  const LlmConfig& config() const { return config_; }

 private:
  struct Http;
  struct Outcome;
  Outcome attempt(const std::string& body);
  std::string redact(std::string text) const;

  LlmConfig config_;
  TranscriptWriter* transcript_;
  LlmClock clock_;
  std::string endpoint_;
  std::string endpoint_shown_;  // endpoint_ without user-info
  std::unique_ptr<Http> http_;
  std::unique_ptr<ResponseCache> cache_;
  Rng jitter_;
  Stats stats_;
};

// Delay asked for by a Retry-After header value: delta-seconds ("120") or an HTTP-date
// ("Wed, 21 Oct 2015 07:28:00 GMT", measured from `now`, never negative). nullopt when unparseable.
std::optional<std::chrono::milliseconds> parse_retry_after(const std::string& value,
                                                           std::chrono::system_clock::time_point now);

// `url` with any user-info ("user:pass@") replaced by "***@".
std::string url_without_credentials(const std::string& url);

}  // namespace mcv::synth
