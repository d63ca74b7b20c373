#include "synth/llm_client.h"

#include <curl/curl.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <mutex>
#include <random>
#include <thread>
#include <tuple>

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

// The error object of a body: OpenAI's, Azure's, llama.cpp's and newer vLLM's {"error": {...}}, or older vLLM's
// top-level {"object": "error", "message": ..., "param": ...}. Null when the body is neither.
Json error_object(const std::string& body) {
  const Json j = Json::parse(body, nullptr, false);
  if (!j.is_object()) return Json();
  if (j.contains("error") && j["error"].is_object()) return j["error"];
  if (j.contains("message") && j["message"].is_string()) return j;
  return Json();
}

std::string string_field(const Json& j, const char* name) {
  return j.is_object() && j.contains(name) && j[name].is_string() ? j[name].get<std::string>() : std::string();
}

// The server's own error text, if the body has one (see error_object; Ollama's {"error": "..."} too).
std::string server_message(const std::string& body) {
  const Json j = Json::parse(body, nullptr, false);
  if (j.is_object() && j.contains("error") && j["error"].is_string()) return j["error"].get<std::string>();
  const std::string m = string_field(error_object(body), "message");
  return m.empty() ? excerpt(body) : m;
}

// The parameter of `params` a 400 body names as unsupported, or "": error.param with code
// unsupported_parameter / unsupported_value, or a message "Unsupported parameter: 'X'" / "Unsupported value: 'X'".
std::string rejected_parameter(const std::string& body, const Json& params) {
  const Json e = error_object(body);
  const std::string code = string_field(e, "code"), param = string_field(e, "param");
  const std::string message = string_field(e, "message");
  std::string named;
  if (!param.empty() && (code == "unsupported_parameter" || code == "unsupported_value")) named = param;
  for (const char* lead : {"Unsupported parameter: '", "Unsupported value: '"}) {
    const auto at = message.find(lead);
    if (!named.empty() || at == std::string::npos) continue;
    const auto from = at + std::char_traits<char>::length(lead);
    const auto to = message.find('\'', from);
    if (to != std::string::npos) named = message.substr(from, to - from);
  }
  return params.contains(named) && named != "model" ? named : "";
}

// What it means for the run that `param` (sent as `value`) is no longer sent, in words.
std::string consequence_of_dropping(const std::string& param, const Json& value) {
  const std::string v = value.dump();
  if (param == "temperature")
    return "the designer ran at the provider's default temperature, not at the requested " + v;
  if (param == "seed") return "the answers were not seeded (seed " + v + " was requested): they are not reproducible "
                              "by seed";
  if (param == "reasoning_effort") return "the model's default reasoning effort was used, not the requested " + v;
  if (!token_limit_alias(param).empty()) return "the answers had no token limit (" + v + " was requested)";
  return "it was not sent (" + v + " was requested)";
}

long long to_ms(std::chrono::milliseconds d) { return static_cast<long long>(d.count()); }

long long count_field(const Json& j, const char* name) {
  return j.is_object() && j.contains(name) && j[name].is_number_integer() ? j[name].get<long long>() : 0;
}

constexpr const char* kReasoningEfforts[] = {"none", "minimal", "low", "medium", "high"};

}  // namespace

ChatUsage usage_from_json(const Json& usage) {
  ChatUsage u;
  if (!usage.is_object()) return u;
  u.reports = 1;
  u.prompt_tokens = count_field(usage, "prompt_tokens");
  u.completion_tokens = count_field(usage, "completion_tokens");
  if (usage.contains("completion_tokens_details")) {
    const Json& d = usage["completion_tokens_details"];
    if (d.is_object() && d.contains("reasoning_tokens") && d["reasoning_tokens"].is_number_integer()) {
      u.reasoning_tokens = d["reasoning_tokens"].get<long long>();
      u.reasoning_reports = 1;
    }
  }
  return u;
}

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

LlmConfig LlmConfig::from_environment(const std::function<const char*(const char*)>& getenv_fn,
                                     const std::string& provider) {
  const auto get = [&](const std::string& name) -> std::string {
    const char* v = getenv_fn ? getenv_fn(name.c_str()) : std::getenv(name.c_str());
    return v ? std::string(v) : std::string();
  };
  // The first of `names` that is set, with its name.
  const auto first_set = [&](std::vector<std::string> names) -> std::pair<std::string, std::string> {
    for (const std::string& n : names)
      if (std::string v = get(n); !v.empty()) return {std::move(v), n};
    return {};
  };
  LlmConfig c;
  c.provider = !provider.empty() ? provider : get("MCVERIFY_LLM_PROVIDER");
  if (c.provider.empty()) c.provider = "generic";
  const ProviderProfile& p = c.profile();  // InputError for an unknown name
  std::vector<std::string> urls = {"MCVERIFY_LLM_BASE_URL"}, keys = {"MCVERIFY_LLM_API_KEY"};
  urls.insert(urls.end(), p.base_url_variables.begin(), p.base_url_variables.end());
  keys.insert(keys.end(), p.key_variables.begin(), p.key_variables.end());
  c.base_url = first_set(urls).first;
  c.model = get("MCVERIFY_LLM_MODEL");
  c.api_version = get("MCVERIFY_LLM_API_VERSION");
  std::tie(c.api_key, c.api_key_source) = first_set(keys);
  return c;
}

std::string LlmConfig::effective_base_url() const { return base_url.empty() ? profile().default_base_url : base_url; }

std::string LlmConfig::effective_api_version() const {
  return api_version.empty() ? profile().default_api_version : api_version;
}

void LlmConfig::validate() const {
  const ProviderProfile& p = profile();
  std::string url_variables = "MCVERIFY_LLM_BASE_URL";
  for (const std::string& v : p.base_url_variables) url_variables += ", " + v;
  require(!effective_base_url().empty(),
          "LLM base URL: the " + p.name + " profile has none by default (set " + url_variables +
              " or --llm-base-url, e.g. https://RESOURCE.openai.azure.com)");
  const std::string url = lower(effective_base_url());
  require(url.rfind("http://", 0) == 0 || url.rfind("https://", 0) == 0,
          "LLM base URL \"" + url_without_credentials(effective_base_url()) +
              "\": expected an http:// or https:// URL (set MCVERIFY_LLM_BASE_URL or --llm-base-url)");
  require(!model.empty(), "LLM model: none given (set MCVERIFY_LLM_MODEL or --llm-model" +
                              std::string(p.path.find("{model}") != std::string::npos ? "; the deployment name)" : ")"));
  require(!temperature || (*temperature >= 0.0 && *temperature <= 2.0),
          fmt::format("LLM temperature: expected a value in [0, 2], found {}", temperature.value_or(0.0)));
  require(!max_tokens || *max_tokens > 0, "LLM max_tokens: expected a positive number");
  require(reasoning_effort.empty() || std::find(std::begin(kReasoningEfforts), std::end(kReasoningEfforts),
                                                reasoning_effort) != std::end(kReasoningEfforts),
          "LLM reasoning effort \"" + reasoning_effort + "\": expected none, minimal, low, medium or high");
  require(!p.needs_api_version() || !effective_api_version().empty(),
          "LLM API version: the " + p.name + " profile needs one (set MCVERIFY_LLM_API_VERSION or --llm-api-version)");
  require(api_version.find_first_of("\r\n&#?") == std::string::npos,
          "LLM API version \"" + api_version + "\": expected a version such as 2024-10-21");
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
  bool cut_off = false;  // finish_reason "length": the answer is incomplete
  std::string content;
  std::string finish_reason;
  std::string served_model;
  Json usage;
  std::string body;                                    // the response body (for 4xx error objects)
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
  const ProviderProfile& profile = config_.profile();
  endpoint_ = provider_endpoint(profile, config_.effective_base_url(), config_.model, config_.effective_api_version());
  endpoint_shown_ = url_without_credentials(endpoint_);
  parameters_ = Json{{"model", config_.model}};
  if (const auto t = config_.temperature ? config_.temperature : profile.default_temperature) parameters_["temperature"] = *t;
  if (config_.seed) parameters_["seed"] = *config_.seed;
  if (config_.max_tokens) parameters_[profile.token_limit_field] = *config_.max_tokens;
  if (!config_.reasoning_effort.empty()) parameters_["reasoning_effort"] = config_.reasoning_effort;
  if (!config_.cache_dir.empty()) cache_ = std::make_unique<ResponseCache>(config_.cache_dir);

  curl_global_once();
  http_->curl = curl_easy_init();
  if (!http_->curl) throw ServiceError("libcurl: cannot create an easy handle");
  http_->limit = config_.max_response_bytes;
  http_->headers = curl_slist_append(http_->headers, "Content-Type: application/json");
  http_->headers = curl_slist_append(http_->headers, "Accept: application/json");
  http_->headers = curl_slist_append(http_->headers, "Expect:");  // no 100-continue round trip
  if (!config_.api_key.empty()) {
    const std::string auth = profile.auth_header + config_.api_key;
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
  return "llm: model " + config_.model + " at " + url_without_credentials(config_.effective_base_url()) +
         (config_.provider == "generic" ? "" : " (provider " + config_.provider + ")");
}

std::string LlmClient::auth_header_shown() const {
  if (config_.api_key.empty()) return "";
  return config_.profile().auth_header + "[key from " +
         (config_.api_key_source.empty() ? std::string("the configuration") : config_.api_key_source) + ", not shown]";
}

std::vector<std::string> LlmClient::service_notes() const {
  std::vector<std::string> out;
  if (!served_models_.empty()) {
    std::string names;
    for (const std::string& m : served_models_) names += (names.empty() ? "" : ", ") + m;
    out.push_back("the server named the model of its answers: " + names + " (requested: " + config_.model + ")");
  }
  out.insert(out.end(), notes_.begin(), notes_.end());
  return out;
}

std::string LlmClient::redact(std::string text) const {
  const std::string& key = config_.api_key;
  if (key.empty()) return text;
  for (auto pos = text.find(key); pos != std::string::npos; pos = text.find(key, pos)) {
    text.replace(pos, key.size(), "[redacted]");
  }
  return text;
}

Json LlmClient::request_body(const std::vector<Message>& messages) const {
  Json body = parameters_;
  body["messages"] = messages_to_json(messages);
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

  out.body = h.body;
  if (const auto it = h.response_headers.find("retry-after"); it != h.response_headers.end()) {
    out.retry_after = parse_retry_after(it->second, clock_.wall_now());
  }
  // Azure and OpenAI also send the wait in milliseconds; it is the more precise of the two.
  if (const auto it = h.response_headers.find("retry-after-ms"); it != h.response_headers.end()) {
    const std::string v = trim(it->second);
    if (!v.empty() && v.size() < 10 && std::all_of(v.begin(), v.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); }))
      out.retry_after = std::chrono::milliseconds(std::stoll(v));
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
  out.served_model = string_field(j, "model");
  if (j.is_object() && j.contains("usage")) out.usage = j["usage"];
  if (!content) {
    out.error = fmt::format("response from {} has no choices[0].message.content (a string); body starts: {}", at,
                            excerpt(h.body));
    return out;
  }
  out.content = content->get<std::string>();
  if (out.finish_reason == "length") {
    out.cut_off = true;
    out.error = fmt::format("the answer from {} was cut off by the token limit (finish_reason \"length\", {} "
                            "completion tokens)",
                            at, usage_from_json(out.usage).completion_tokens);
    return out;
  }
  out.ok = true;
  return out;
}

void LlmClient::record(const TranscriptEntry& e) {
  last_.push_back(e);
  if (transcript_) transcript_->append(e);
}

// Sends `body` up to max_attempts times while the failure is retryable. Returns the last outcome (an answer, a cut
// off answer or a failure that is not retried); throws ServiceError when the retries are spent or the server asks
// to wait longer than max_wait.
LlmClient::Outcome LlmClient::send(const Json& body_json, const TranscriptEntry& base, const std::string& note) {
  const std::string body = canonical_json(body_json);
  Json params = body_json;
  params.erase("messages");
  std::string last_error;
  for (int k = 1; k <= config_.max_attempts; ++k) {
    TranscriptEntry e = base;
    e.attempt = k;
    e.parameters = params;
    e.note = note;
    e.started_at = utc_timestamp(clock_.wall_now());
    const auto t0 = std::chrono::steady_clock::now();
    Outcome out = attempt(body);
    e.latency_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    e.finished_at = utc_timestamp(clock_.wall_now());
    e.status = out.status;
    e.finish_reason = out.finish_reason;
    e.usage = out.usage;
    e.served_model = out.served_model;
    ChatUsage u = usage_from_json(out.usage);
    u.seconds = e.latency_ms / 1000.0;
    stats_.usage += u;
    if (!out.served_model.empty() &&
        std::find(served_models_.begin(), served_models_.end(), out.served_model) == served_models_.end())
      served_models_.push_back(out.served_model);
    e.ok = out.ok;
    if (out.ok || out.cut_off) e.response = out.content;
    if (!out.ok) e.error = redact(out.error);
    record(e);
    if (out.ok || out.cut_off || !out.retryable) {
      out.error = e.error;
      return out;
    }
    last_error = e.error;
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
      std::uniform_real_distribution<double> u01(0.0, b / 2.0);
      wait = std::chrono::milliseconds(static_cast<long long>(b / 2.0 + u01(jitter_)));
    }
    stats_.waits.push_back(wait);
    clock_.sleep_for(wait);
  }
  throw ServiceError(fmt::format("LLM request failed after {} attempts (model {}): {}", config_.max_attempts,
                                 config_.model, last_error));
}

// When `out` is an HTTP 400 naming a parameter of the request as unsupported: renames the token limit to its
// other name (first time) or drops the parameter, records a service note, and returns the transcript note of
// the next attempt. nullopt when there is nothing (left) to adjust.
std::optional<std::string> LlmClient::adjust_for_rejection(const Outcome& out) {
  if (out.status != 400) return std::nullopt;
  const std::string param = rejected_parameter(out.body, parameters_);
  if (param.empty() || adjusted_[param] > 0) return std::nullopt;
  ++adjusted_[param];
  const Json value = parameters_[param];
  const std::string why = fmt::format("the server rejected {} = {} (HTTP 400: {})", param, value.dump(),
                                      redact(server_message(out.body)));
  parameters_.erase(param);
  const std::string alias = token_limit_alias(param);
  if (!alias.empty() && adjusted_[alias] == 0) {
    ++adjusted_[alias];
    parameters_[alias] = value;
    notes_.push_back(why + "; the token limit was sent as " + alias + " instead");
    return "retry with the token limit as " + alias + ": " + why;
  }
  notes_.push_back(why + "; every later request was sent without it, so " + consequence_of_dropping(param, value));
  return "retry without " + param + ": " + why;
}

std::string LlmClient::complete(const std::vector<Message>& messages) {
  require(!messages.empty(), "LlmClient::complete: the conversation has no messages");
  last_.clear();
  TranscriptEntry base;
  base.exchange = transcript_ ? transcript_->next_exchange() : 0;
  base.source = name();
  base.model = config_.model;
  base.endpoint = endpoint_shown_;
  base.messages = messages;
  base.messages_hash = messages_hash(messages);

  std::string note;           // why this request differs from the previous one
  std::optional<int> raised;  // the token limit of a retry after a cut-off answer
  while (true) {
    Json body = request_body(messages);
    const std::string field = config_.profile().token_limit_field;
    const std::string limit_field = body.contains(field) ? field : token_limit_alias(field);
    if (raised) body[limit_field] = *raised;
    base.request_key = ResponseCache::key(body);
    if (cache_) {
      if (auto hit = cache_->lookup(base.request_key)) {
        ++stats_.cache_hits;
        TranscriptEntry e = base;
        e.ok = true;
        e.cached = true;
        e.response = *hit;
        e.note = note;
        e.started_at = e.finished_at = utc_timestamp(clock_.wall_now());
        record(e);
        return *hit;
      }
    }
    const Outcome out = send(body, base, note);
    if (out.ok) {
      if (cache_) cache_->store(body, out.content);
      return out.content;
    }
    if (out.cut_off) {
      const bool has_limit = body.contains(limit_field) && body[limit_field].is_number_integer();
      if (!has_limit || raised) {
        throw ServiceError(out.error + (has_limit ? fmt::format(" even with the limit raised to {}", *raised)
                                                  : std::string(" (no limit was set: the server's own limit or the "
                                                                "model's context)")) +
                           "; the answer is not used. Raise --llm-max-tokens, or use a model with a larger context");
      }
      raised = static_cast<int>(std::min<long long>(2LL * body[limit_field].get<int>(), std::numeric_limits<int>::max()));
      note = fmt::format("retry with {} = {}: the previous answer was cut off by the token limit of {}", limit_field,
                         *raised, body[limit_field].get<int>());
      notes_.push_back((base.exchange ? fmt::format("exchange {}: ", base.exchange) : std::string()) + note);
      continue;
    }
    if (const auto adjusted = adjust_for_rejection(out)) {
      note = *adjusted;
      continue;
    }
    throw ServiceError(out.error);
  }
}

}  // namespace mcv::synth
