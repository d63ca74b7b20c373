#include "synth/llm_client.h"

#include <curl/curl.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <map>
#include <mutex>
#include <random>
#include <thread>

#include <fmt/format.h>

#include "core/error.h"

namespace mcv::synth {

namespace {

// curl_global_init is not thread-safe; run it once per process before the first handle.
void curl_global_once() {
  static std::once_flag flag;
  std::call_once(flag, [] {
    if (curl_global_init(CURL_GLOBAL_DEFAULT) != CURLE_OK) throw ServiceError("libcurl: global initialisation failed");
  });
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// The first `n` characters of a body, for error messages, on one line.
std::string excerpt(const std::string& text, std::size_t n = 200) {
  std::string out = text.substr(0, n);
  for (char& c : out) {
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  }
  if (text.size() > n) out += "...";
  return out;
}

// The server's own error text, if the body is an OpenAI-style {"error": {"message": ...}} (or a string).
std::string server_message(const std::string& body) {
  const Json j = Json::parse(body, nullptr, false);
  if (j.is_object() && j.contains("error")) {
    const Json& e = j["error"];
    if (e.is_string()) return e.get<std::string>();
    if (e.is_object() && e.contains("message") && e["message"].is_string()) return e["message"].get<std::string>();
  }
  return excerpt(body);
}

long long to_ms(std::chrono::milliseconds d) { return static_cast<long long>(d.count()); }

}  // namespace

std::string url_without_credentials(const std::string& url) {
  const auto scheme = url.find("://");
  if (scheme == std::string::npos) return url;
  const auto host_start = scheme + 3;
  const auto path_start = url.find_first_of("/?#", host_start);
  const auto at = url.rfind('@', path_start == std::string::npos ? std::string::npos : path_start);
  if (at == std::string::npos || at < host_start) return url;
  return url.substr(0, host_start) + "***" + url.substr(at);
}

std::optional<std::chrono::milliseconds> parse_retry_after(const std::string& value,
                                                           std::chrono::system_clock::time_point now) {
  const std::string v = trim(value);
  if (v.empty()) return std::nullopt;
  if (std::all_of(v.begin(), v.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); })) {
    if (v.size() > 9) return std::chrono::milliseconds(std::chrono::hours(24 * 365 * 30));  // absurdly long
    return std::chrono::milliseconds(std::stoll(v) * 1000);
  }
  const time_t when = curl_getdate(v.c_str(), nullptr);
  if (when == static_cast<time_t>(-1)) return std::nullopt;
  const auto delta = std::chrono::system_clock::from_time_t(when) - now;
  return std::max(std::chrono::milliseconds(0), std::chrono::duration_cast<std::chrono::milliseconds>(delta));
}

// ---------------------------------------------------------------------------------------------------------------
// Configuration

LlmConfig LlmConfig::from_environment(const std::function<const char*(const char*)>& getenv_fn) {
  const auto get = [&](const char* name) -> std::string {
    const char* v = getenv_fn ? getenv_fn(name) : std::getenv(name);
    return v ? std::string(v) : std::string();
  };
  LlmConfig c;
  if (const std::string url = get("MCVERIFY_LLM_BASE_URL"); !url.empty()) c.base_url = url;
  c.model = get("MCVERIFY_LLM_MODEL");
  if (std::string key = get("MCVERIFY_LLM_API_KEY"); !key.empty()) {
    c.api_key = std::move(key);
    c.api_key_source = "MCVERIFY_LLM_API_KEY";
  } else if (std::string okey = get("OPENAI_API_KEY"); !okey.empty()) {
    c.api_key = std::move(okey);
    c.api_key_source = "OPENAI_API_KEY";
  }
  return c;
}

void LlmConfig::validate() const {
  const std::string url = lower(base_url);
  require(url.rfind("http://", 0) == 0 || url.rfind("https://", 0) == 0,
          "LLM base URL \"" + url_without_credentials(base_url) +
              "\": expected an http:// or https:// URL (set MCVERIFY_LLM_BASE_URL or --llm-base-url)");
  require(!model.empty(), "LLM model: none given (set MCVERIFY_LLM_MODEL or --llm-model)");
  require(temperature >= 0.0 && temperature <= 2.0,
          fmt::format("LLM temperature: expected a value in [0, 2], found {}", temperature));
  require(!max_tokens || *max_tokens > 0, "LLM max_tokens: expected a positive number");
  require(max_attempts >= 1 && max_attempts <= 20,
          fmt::format("LLM max_attempts: expected 1..20, found {}", max_attempts));
  require(connect_timeout.count() > 0, "LLM connect timeout: expected a positive duration");
  require(request_timeout.count() > 0, "LLM request timeout: expected a positive duration");
  require(initial_backoff.count() >= 0 && max_wait.count() >= 0, "LLM backoff: expected non-negative durations");
  require(max_response_bytes > 0, "LLM max_response_bytes: expected a positive size");
  require(api_key.find_first_of("\r\n") == std::string::npos, "LLM API key: contains a line break");
}

LlmClock LlmClock::real() {
  return {[] { return std::chrono::system_clock::now(); },
          [](std::chrono::milliseconds d) { std::this_thread::sleep_for(d); }};
}

// ---------------------------------------------------------------------------------------------------------------
// One curl easy handle with its header list, reused across attempts (keeps the connection alive).

struct LlmClient::Http {
  CURL* curl = nullptr;
  curl_slist* headers = nullptr;
  // Per-attempt state the callbacks fill.
  std::string body;
  std::map<std::string, std::string> response_headers;  // lower-case names, last response only
  std::size_t limit = 0;
  bool overflow = false;
  char errbuf[CURL_ERROR_SIZE] = {0};

  ~Http() {
    if (headers) curl_slist_free_all(headers);
    if (curl) curl_easy_cleanup(curl);
  }

  static size_t on_body(char* data, size_t size, size_t n, void* self) {
    auto* h = static_cast<Http*>(self);
    const size_t bytes = size * n;
    if (h->body.size() + bytes > h->limit) {
      h->overflow = true;
      return 0;  // aborts the transfer with CURLE_WRITE_ERROR
    }
    h->body.append(data, bytes);
    return bytes;
  }

  static size_t on_header(char* data, size_t size, size_t n, void* self) {
    auto* h = static_cast<Http*>(self);
    const std::string line(data, size * n);
    if (line.rfind("HTTP/", 0) == 0) {
      h->response_headers.clear();  // a new response (after 100 Continue or a proxy's answer)
    } else if (const auto colon = line.find(':'); colon != std::string::npos) {
      h->response_headers[lower(trim(line.substr(0, colon)))] = trim(line.substr(colon + 1));
    }
    return size * n;
  }
};

struct LlmClient::Outcome {
  bool ok = false;
  bool retryable = false;
  int status = 0;
  std::string content;
  std::string finish_reason;
  Json usage;
  std::string error;                                   // set when !ok
  std::optional<std::chrono::milliseconds> retry_after;  // server's request
};

LlmClient::LlmClient(LlmConfig config, TranscriptWriter* transcript, LlmClock clock)
    : config_(std::move(config)),
      transcript_(transcript),
      clock_(std::move(clock)),
      http_(std::make_unique<Http>()),
      jitter_(mix_seed(config_.jitter_seed, 0)) {
  config_.validate();
  require(static_cast<bool>(clock_.wall_now) && static_cast<bool>(clock_.sleep_for),
          "LlmClient: clock functions must be set");
  std::string base = config_.base_url;
  while (!base.empty() && base.back() == '/') base.pop_back();
  endpoint_ = base + "/chat/completions";
  endpoint_shown_ = url_without_credentials(endpoint_);
  if (!config_.cache_dir.empty()) cache_ = std::make_unique<ResponseCache>(config_.cache_dir);

  curl_global_once();
  http_->curl = curl_easy_init();
  if (!http_->curl) throw ServiceError("libcurl: cannot create an easy handle");
  http_->limit = config_.max_response_bytes;
  http_->headers = curl_slist_append(http_->headers, "Content-Type: application/json");
  http_->headers = curl_slist_append(http_->headers, "Accept: application/json");
  http_->headers = curl_slist_append(http_->headers, "Expect:");  // no 100-continue round trip
  if (!config_.api_key.empty()) {
    const std::string auth = "Authorization: Bearer " + config_.api_key;
    http_->headers = curl_slist_append(http_->headers, auth.c_str());
  }
  CURL* c = http_->curl;
  bool set_ok = true;
  const auto set = [&](CURLcode rc) { set_ok = set_ok && rc == CURLE_OK; };
  set(curl_easy_setopt(c, CURLOPT_URL, endpoint_.c_str()));
  set(curl_easy_setopt(c, CURLOPT_NOSIGNAL, 1L));
  set(curl_easy_setopt(c, CURLOPT_PROTOCOLS_STR, "http,https"));
  set(curl_easy_setopt(c, CURLOPT_REDIR_PROTOCOLS_STR, "http,https"));
  set(curl_easy_setopt(c, CURLOPT_FOLLOWLOCATION, 0L));
  set(curl_easy_setopt(c, CURLOPT_HTTPHEADER, http_->headers));
  set(curl_easy_setopt(c, CURLOPT_CONNECTTIMEOUT_MS, static_cast<long>(config_.connect_timeout.count())));
  set(curl_easy_setopt(c, CURLOPT_TIMEOUT_MS, static_cast<long>(config_.request_timeout.count())));
  set(curl_easy_setopt(c, CURLOPT_WRITEFUNCTION, &Http::on_body));
  set(curl_easy_setopt(c, CURLOPT_WRITEDATA, http_.get()));
  set(curl_easy_setopt(c, CURLOPT_HEADERFUNCTION, &Http::on_header));
  set(curl_easy_setopt(c, CURLOPT_HEADERDATA, http_.get()));
  set(curl_easy_setopt(c, CURLOPT_ERRORBUFFER, http_->errbuf));
  set(curl_easy_setopt(c, CURLOPT_POST, 1L));
  if (!set_ok) throw ServiceError("libcurl: cannot configure the handle (a required option is unsupported)");
}

LlmClient::~LlmClient() = default;

std::string LlmClient::describe() const {
  return "llm: model " + config_.model + " at " + url_without_credentials(config_.base_url);
}

std::string LlmClient::redact(std::string text) const {
  const std::string& key = config_.api_key;
  if (key.empty()) return text;
  for (auto pos = text.find(key); pos != std::string::npos; pos = text.find(key, pos)) {
    text.replace(pos, key.size(), "[redacted]");
  }
  return text;
}

Json LlmClient::cache_request(const std::vector<Message>& messages) const {
  return Json{{"model", config_.model},
              {"messages", messages_to_json(messages)},
              {"temperature", config_.temperature},
              {"seed", config_.seed ? Json(*config_.seed) : Json()},
              {"max_tokens", config_.max_tokens ? Json(*config_.max_tokens) : Json()}};
}

Json LlmClient::request_body(const std::vector<Message>& messages) const {
  Json body{{"model", config_.model}, {"messages", messages_to_json(messages)}, {"temperature", config_.temperature}};
  if (config_.seed) body["seed"] = *config_.seed;
  if (config_.max_tokens) body["max_tokens"] = *config_.max_tokens;
  return body;
}

LlmClient::Outcome LlmClient::attempt(const std::string& body) {
  Http& h = *http_;
  h.body.clear();
  h.response_headers.clear();
  h.overflow = false;
  h.errbuf[0] = '\0';
  curl_easy_setopt(h.curl, CURLOPT_POSTFIELDS, body.c_str());
  curl_easy_setopt(h.curl, CURLOPT_POSTFIELDSIZE_LARGE, static_cast<curl_off_t>(body.size()));
  ++stats_.http_attempts;
  const CURLcode rc = curl_easy_perform(h.curl);

  Outcome out;
  long status = 0;
  curl_easy_getinfo(h.curl, CURLINFO_RESPONSE_CODE, &status);
  out.status = static_cast<int>(status);
  const std::string curl_text = h.errbuf[0] ? std::string(h.errbuf) : std::string(curl_easy_strerror(rc));
  const std::string at = endpoint_shown_;

  if (rc != CURLE_OK) {
    out.retryable = true;
    switch (rc) {
      case CURLE_OPERATION_TIMEDOUT:
        out.error = fmt::format("request to {} timed out (connect timeout {} ms, request timeout {} ms): {}", at,
                                to_ms(config_.connect_timeout), to_ms(config_.request_timeout), curl_text);
        break;
      case CURLE_COULDNT_CONNECT:
      case CURLE_COULDNT_RESOLVE_HOST:
      case CURLE_COULDNT_RESOLVE_PROXY:
        out.error = fmt::format("cannot connect to {} (is the server running and the URL right?): {}", at,
                                curl_text);
        break;
      case CURLE_PARTIAL_FILE: {
        curl_off_t expected = -1;
        curl_easy_getinfo(h.curl, CURLINFO_CONTENT_LENGTH_DOWNLOAD_T, &expected);
        out.error = fmt::format("truncated response from {}: received {} of {} bytes ({})", at, h.body.size(),
                                static_cast<long long>(expected), curl_text);
        break;
      }
      case CURLE_WRITE_ERROR:
        if (h.overflow) {
          out.retryable = false;
          out.error = fmt::format("response from {} exceeds the limit of {} bytes", at, config_.max_response_bytes);
          break;
        }
        [[fallthrough]];
      case CURLE_GOT_NOTHING:
      case CURLE_RECV_ERROR:
      case CURLE_SEND_ERROR:
        out.error = fmt::format("transfer with {} failed: {}", at, curl_text);
        break;
      default:
        out.retryable = false;
        out.error = fmt::format("request to {} failed: {} (curl error {})", at, curl_text, static_cast<int>(rc));
    }
    return out;
  }

  if (const auto it = h.response_headers.find("retry-after"); it != h.response_headers.end()) {
    out.retry_after = parse_retry_after(it->second, clock_.wall_now());
  }

  if (status == 401 || status == 403) {
    std::string hint = config_.api_key.empty()
                           ? " (no API key was set)"
                           : (config_.api_key_source.empty() || config_.api_key_source == "MCVERIFY_LLM_API_KEY"
                                  ? ""
                                  : " (the key was taken from " + config_.api_key_source + ")");
    out.error = fmt::format("authentication failed: check MCVERIFY_LLM_API_KEY{} (HTTP {} from {}: {})", hint, status,
                            at, server_message(h.body));
    return out;
  }
  if (status == 404) {
    out.error = fmt::format("model or endpoint not found: {}, model {} (HTTP 404: {})", at, config_.model,
                            server_message(h.body));
    return out;
  }
  if (status == 408 || status == 429 || status >= 500) {
    out.retryable = true;
    out.error = fmt::format("HTTP {} from {}: {}", status, at, server_message(h.body));
    return out;
  }
  if (status < 200 || status >= 300) {
    out.error = fmt::format("HTTP {} from {} (model {}): {}", status, at, config_.model, server_message(h.body));
    return out;
  }

  // A Content-Length the body does not match means a truncated transfer curl did not flag (identity encoding).
  curl_off_t expected = -1;
  curl_easy_getinfo(h.curl, CURLINFO_CONTENT_LENGTH_DOWNLOAD_T, &expected);
  if (expected >= 0 && h.response_headers.count("content-encoding") == 0 &&
      static_cast<curl_off_t>(h.body.size()) != expected) {
    out.retryable = true;
    out.error = fmt::format("truncated response from {}: received {} of {} bytes", at, h.body.size(),
                            static_cast<long long>(expected));
    return out;
  }

  Json j;
  try {
    j = Json::parse(h.body);
  } catch (const Json::parse_error& e) {
    out.error = fmt::format("malformed JSON in the response from {} (HTTP {}): {}; body starts: {}", at, status,
                            e.what(), excerpt(h.body));
    return out;
  }
  const Json* content = nullptr;
  if (j.is_object() && j.contains("choices") && j["choices"].is_array() && !j["choices"].empty()) {
    const Json& choice = j["choices"][0];
    if (choice.is_object() && choice.contains("message") && choice["message"].is_object()) {
      const Json& msg = choice["message"];
      if (msg.contains("content") && msg["content"].is_string()) content = &msg["content"];
    }
    if (choice.is_object() && choice.contains("finish_reason") && choice["finish_reason"].is_string()) {
      out.finish_reason = choice["finish_reason"].get<std::string>();
    }
  }
  if (!content) {
    out.error = fmt::format("response from {} has no choices[0].message.content (a string); body starts: {}", at,
                            excerpt(h.body));
    return out;
  }
  out.ok = true;
  out.content = content->get<std::string>();
  if (j.contains("usage")) out.usage = j["usage"];
  return out;
}

std::string LlmClient::complete(const std::vector<Message>& messages) {
  require(!messages.empty(), "LlmClient::complete: the conversation has no messages");
  const Json key_request = cache_request(messages);
  const std::string key = ResponseCache::key(key_request);
  const std::size_t exchange = transcript_ ? transcript_->next_exchange() : 0;

  TranscriptEntry base;
  base.exchange = exchange;
  base.source = name();
  base.model = config_.model;
  base.endpoint = endpoint_shown_;
  base.messages = messages;
  base.messages_hash = messages_hash(messages);
  base.request_key = key;
  const auto record = [&](TranscriptEntry e) {
    if (transcript_) transcript_->append(e);
  };

  if (cache_) {
    if (auto hit = cache_->lookup(key)) {
      ++stats_.cache_hits;
      TranscriptEntry e = base;
      e.ok = true;
      e.cached = true;
      e.response = *hit;
      e.started_at = e.finished_at = utc_timestamp(clock_.wall_now());
      record(e);
      return *hit;
    }
  }

  const std::string body = canonical_json(request_body(messages));
  std::string last_error;
  for (int k = 1; k <= config_.max_attempts; ++k) {
    TranscriptEntry e = base;
    e.attempt = k;
    e.started_at = utc_timestamp(clock_.wall_now());
    const auto t0 = std::chrono::steady_clock::now();
    Outcome out = attempt(body);
    e.latency_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    e.finished_at = utc_timestamp(clock_.wall_now());
    e.status = out.status;
    e.finish_reason = out.finish_reason;
    e.usage = out.usage;
    if (out.ok) {
      e.ok = true;
      e.response = out.content;
      record(e);
      if (cache_) cache_->store(key_request, out.content);
      return out.content;
    }
    e.error = redact(out.error);
    record(e);
    last_error = e.error;
    if (!out.retryable) throw ServiceError(last_error);
    if (k == config_.max_attempts) break;

    std::chrono::milliseconds wait{0};
    if (out.retry_after) {
      if (*out.retry_after > config_.max_wait) {
        throw ServiceError(fmt::format("{}; the server asks to wait {} ms before retrying (Retry-After), more than "
                                       "the maximum wait of {} ms: giving up",
                                       last_error, to_ms(*out.retry_after), to_ms(config_.max_wait)));
      }
      wait = *out.retry_after;
    } else {
      const double b = std::min<double>(static_cast<double>(config_.max_wait.count()),
                                        static_cast<double>(config_.initial_backoff.count()) * std::ldexp(1.0, k - 1));
      std::uniform_real_distribution<double> u(0.0, b / 2.0);
      wait = std::chrono::milliseconds(static_cast<long long>(b / 2.0 + u(jitter_)));
    }
    stats_.waits.push_back(wait);
    clock_.sleep_for(wait);
  }
  throw ServiceError(fmt::format("LLM request failed after {} attempts (model {}): {}", config_.max_attempts,
                                 config_.model, last_error));
}

}  // namespace mcv::synth
