#pragma once
// An OpenAI-compatible chat-completions client over libcurl: hosted models (OpenAI, Azure OpenAI) and local
// servers (Ollama, vLLM, llama.cpp server) alike, each addressed through its provider profile (llm_provider.h).
//
// Request:  POST to the profile's URL (generic: {base_url}/chat/completions)
//           {"model", "messages": [{"role", "content"}...], "temperature"?, "seed"?, <token limit>?,
//            "reasoning_effort"?}: each parameter only when the user set it or the profile has a default for it
//           (generic: temperature 0 always); the token limit under the profile's name (max_tokens or
//           max_completion_tokens).
// Answer:   choices[0].message.content; the transcript also records the model the server names, its usage
//           (prompt, completion and reasoning tokens where given) and the finish reason.
// Adapting: an HTTP 400 whose error names a parameter of the request as unsupported (error.param, with
//           error.code "unsupported_parameter" / "unsupported_value" or a message "Unsupported parameter: 'X'" /
//           "Unsupported value: 'X'") is answered by sending the request again without it (the token limit is
//           first renamed max_tokens <-> max_completion_tokens), once per parameter, for the rest of the client's
//           life. Each adjustment is a transcript note and a service note (service_notes()) saying plainly what the
//           run then was not (e.g. not at the requested temperature).
// Cut off:  an answer with finish_reason "length" is not accepted and not cached: when a token limit was set it
//           is asked again once with twice the limit (noted); otherwise, or when that is cut off too, the
//           exchange fails with a ServiceError saying so.
// Retries:  timeouts, connection failures, truncated bodies, HTTP 408, 429 and 5xx are retried up to
//           max_attempts in total. The wait before retry k (k = 1, 2, ...) is the server's Retry-After when it
//           sent one (retry-after-ms, or Retry-After in seconds or as an HTTP-date), otherwise "equal jitter"
//           exponential backoff:
//             b_k = min(max_wait, initial_backoff * 2^(k-1)),  wait_k = b_k / 2 + U[0, b_k / 2],
//           with U drawn from a seeded RNG (jitter_seed), so runs are reproducible. A Retry-After longer than
//           max_wait fails at once with a message saying so (waiting less than the server asks only earns
//           another 429).
// Errors:   every failure throws mcv::ServiceError (exit code 4) with an actionable message; 401/403, 404,
//           other 4xx and malformed responses are not retried. The API key is never printed, logged or written.
// Records:  every HTTP attempt and every cache hit is one transcript line (transcript.h); accepted answers
//           are stored in the response cache (cache.h) when a cache folder is configured, keyed by the request
//           body as sent.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/io.h"
#include "core/rng.h"
#include "synth/cache.h"
#include "synth/chat.h"
#include "synth/llm_provider.h"
#include "synth/transcript.h"

namespace mcv::synth {

struct LlmConfig {
  std::string provider = "generic";  // a profile of llm_provider.h
  std::string base_url;        // empty: the profile's default (generic: https://api.openai.com/v1)
  std::string model;           // required (Azure: the deployment name)
  std::string api_key;         // empty: no auth header (typical for local servers)
  std::string api_key_source;  // where the key came from, for messages ("MCVERIFY_LLM_API_KEY", "--llm-api-key")
  std::string api_version;     // {api_version} of the profile's query (Azure); empty: the profile's default
  std::optional<double> temperature;    // in [0, 2]; sent when set, else the profile's default (generic: 0)
  std::optional<std::int64_t> seed;     // sent when set (servers that support it answer reproducibly)
  std::optional<int> max_tokens;        // the token limit, sent when set as the profile's field; > 0
  std::string reasoning_effort;         // sent when set: none, minimal, low, medium or high
  std::chrono::milliseconds connect_timeout{10'000};   // TCP/TLS connect, per attempt
  std::chrono::milliseconds request_timeout{300'000};  // whole attempt, connect included
  int max_attempts = 4;                                // total HTTP attempts per exchange, in [1, 20]
  std::chrono::milliseconds initial_backoff{1'000};    // b_1
  std::chrono::milliseconds max_wait{60'000};          // cap of every wait between attempts
  std::uint64_t jitter_seed = 0;                       // seeds the backoff jitter
  std::size_t max_response_bytes = 16u << 20;          // larger bodies are refused
  std::string cache_dir;                               // empty: no response cache

  // Defaults, then the environment: the profile `provider` (empty: MCVERIFY_LLM_PROVIDER, else generic),
  // MCVERIFY_LLM_BASE_URL (else the profile's base-URL variables, e.g. AZURE_OPENAI_ENDPOINT),
  // MCVERIFY_LLM_MODEL, MCVERIFY_LLM_API_VERSION, and the key from MCVERIFY_LLM_API_KEY or else the profile's key
  // variables (generic, openai: OPENAI_API_KEY; azure: AZURE_OPENAI_API_KEY; local servers: none). Callers apply
  // command-line flags on top (flags override). `getenv` is injectable for tests. Throws InputError for an
  // unknown provider.
  static LlmConfig from_environment(const std::function<const char*(const char*)>& getenv = nullptr,
                                    const std::string& provider = "");

  // Throws InputError naming the setting (and its flag / environment variable) when a value is unusable.
  void validate() const;

  const ProviderProfile& profile() const { return provider_profile(provider); }
  std::string effective_base_url() const;     // base_url, else the profile's default
  std::string effective_api_version() const;  // api_version, else the profile's default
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
  // "llm: model M at URL" (URL without user-info), with " (provider P)" unless generic.
  std::string describe() const override;
  ChatUsage usage() const override { return stats_.usage; }
  // The models the server named in its answers, then every parameter adjustment, in plain words.
  std::vector<std::string> service_notes() const override;

  // The JSON body sent for `messages` with the parameters as currently adjusted.
  Json request_body(const std::vector<Message>& messages) const;
  // What keys the response cache: the request body as sent (model, messages and every parameter sent).
  Json cache_request(const std::vector<Message>& messages) const { return request_body(messages); }
  // The profile's URL (generic: base_url + "/chat/completions", one slash between them).
  std::string endpoint() const { return endpoint_; }
  // The request parameters apart from the messages, as currently adjusted: {"model", "temperature"?, ...}.
  const Json& parameters() const { return parameters_; }
  // The auth header as sent, with the key replaced by "[key from SOURCE]"; empty when no key is set.
  std::string auth_header_shown() const;
  // The transcript entries of the last complete() call (also when it threw), in order.
  const std::vector<TranscriptEntry>& last_attempts() const { return last_; }

  struct Stats {
    int http_attempts = 0;                        // requests actually sent
    int cache_hits = 0;
    std::vector<std::chrono::milliseconds> waits;  // every wait between attempts, in order
    ChatUsage usage;                               // tokens and time of every HTTP answer
  };
  const Stats& stats() const { return stats_; }
  const LlmConfig& config() const { return config_; }

 private:
  struct Http;
  struct Outcome;
  Outcome attempt(const std::string& body);
  Outcome send(const Json& body, const TranscriptEntry& base, const std::string& note);
  std::optional<std::string> adjust_for_rejection(const Outcome& out);
  void record(const TranscriptEntry& e);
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
  Json parameters_;                      // model and the parameters sent, adjusted by the server's rejections
  std::map<std::string, int> adjusted_;  // parameter -> adjustments made (renamed, dropped)
  std::vector<std::string> notes_;       // service notes of those adjustments
  std::vector<std::string> served_models_;
  std::vector<TranscriptEntry> last_;
};

// The tokens of one "usage" object: prompt_tokens, completion_tokens and
// completion_tokens_details.reasoning_tokens (where given); reports = 1 when `usage` is an object, else 0.
ChatUsage usage_from_json(const Json& usage);

// Delay asked for by a Retry-After header value: delta-seconds ("120") or an HTTP-date
// ("Wed, 21 Oct 2015 07:28:00 GMT", measured from `now`, never negative). nullopt when unparseable.
std::optional<std::chrono::milliseconds> parse_retry_after(const std::string& value,
                                                           std::chrono::system_clock::time_point now);

// `url` with any user-info ("user:pass@") replaced by "***@".
std::string url_without_credentials(const std::string& url);

}  // namespace mcv::synth
