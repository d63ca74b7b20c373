#pragma once
// Real HTTP servers on 127.0.0.1 for the LLM client tests: a scripted cpp-httplib server, and a raw TCP server
// for replies httplib will not produce (a Content-Length larger than the body).

#include <atomic>
#include <chrono>
#include <functional>
#include <map>
#include <optional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <httplib.h>

namespace mcv::synth::testing {

// One scripted reply.
struct Reply {
  int status = 200;
  std::string body;
  std::map<std::string, std::string> headers;
  std::chrono::milliseconds delay{0};  // the handler sleeps this long before answering
};

// The body of a successful chat completion whose answer is `content`; `model` and `usage_json` (a JSON object's
// text) as the server would name them (defaults: no model field, 10 prompt + 5 completion tokens).
std::string completion_body(const std::string& content, const std::string& finish_reason = "stop",
                            const std::string& model = "", const std::string& usage_json = "");

// An OpenAI-style error body {"error": {"message": ...}}.
std::string error_body(const std::string& message);

// Looks at a request before the script does: a reply to send instead of the next scripted one (a parameter the
// model rejects, a missing header), or nullopt to answer from the script.
using Gate = std::function<std::optional<Reply>(const httplib::Request&)>;

// Serves POST `path` (default /v1/chat/completions) from a script, one reply per request that passes the gate, in
// order; after the script, 500 "script exhausted". Records every request. Binds 127.0.0.1 on a free port.
class ScriptedServer {
 public:
  explicit ScriptedServer(std::vector<Reply> script, Gate gate = nullptr,
                          const std::string& path = "/v1/chat/completions");
  ~ScriptedServer();

  std::string base_url() const;  // http://127.0.0.1:PORT/v1
  std::string root_url() const;  // http://127.0.0.1:PORT
  int requests() const { return count_.load(); }
  std::vector<httplib::Request> received() const;
  // Times at which requests arrived (steady clock).
  std::vector<std::chrono::steady_clock::time_point> arrivals() const;

 private:
  httplib::Server server_;
  std::thread thread_;
  int port_ = 0;
  std::vector<Reply> script_;
  Gate gate_;
  int scripted_ = 0;  // script replies used (under mutex_)
  std::atomic<int> count_{0};
  mutable std::mutex mutex_;
  std::vector<httplib::Request> received_;
  std::vector<std::chrono::steady_clock::time_point> arrivals_;
};

// Provider behaviour for ScriptedServer, with each provider's own error bodies (as their APIs send them):
// - an OpenAI reasoning model (o-series, GPT-5): requires "Authorization: Bearer KEY"; rejects a temperature other
//   than 1 (400 unsupported_value) and max_tokens (400 unsupported_parameter: "Use 'max_completion_tokens'").
Gate openai_reasoning_gate(const std::string& key);
// - Azure OpenAI: requires "api-key: KEY" (no Authorization header; else 401 with Azure's body) and the query
//   parameter api-version=VERSION (else 404 "Resource not found").
Gate azure_gate(const std::string& key, const std::string& api_version);
// - a local server started without a key (Ollama; vLLM and llama.cpp without --api-key): refuses any auth header
//   with 400, so that a test fails when the client sends a key it should not have picked up.
Gate keyless_gate();

// A raw TCP server on 127.0.0.1: each accepted connection reads one request and gets the next scripted byte
// string verbatim, then the connection is closed.
class RawServer {
 public:
  explicit RawServer(std::vector<std::string> responses);
  ~RawServer();
  std::string base_url() const;
  int connections() const { return count_.load(); }

 private:
  void serve();
  int listen_fd_ = -1;
  int port_ = 0;
  std::vector<std::string> responses_;
  std::atomic<int> count_{0};
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// A loopback port with nothing listening on it (bound, then closed).
int unused_port();

}  // namespace mcv::synth::testing
